"""Seed 002: distributed-observer formation tracking of unicycles behind a virtual leader (an MSc
dissertation whose text stops before its law: the law here is the reconstruction of
``shared/notes/seed-002-observer-law.md``). The law draws nothing from the seed."""
