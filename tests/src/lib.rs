//! Shared helpers of the workspace-level tests (the tests are in `tests/tests/`).
