"""Seed 003: pause-and-go estimation and control of robots on a taped circle with a noisy,
intermittent sonar (Algorithms 1-2, eqs. (1)-(11)). Its team's phases and sonar noise are drawn by
the plant (``robots.track``); the law itself draws nothing."""
