# The project's CI on GitHub Actions: .ci/run (the README's tests, then the smoke bench) on a
# fresh runner, the smoke bench's report and the report page's screenshots kept as an artifact.
name: ci
on: [push, pull_request]
jobs:
  ci:
    runs-on: ubuntu-latest
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - run: bash .ci/run
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: formation-mj-reports
          path: |
            reports/ci/
            reports/screenshots/
