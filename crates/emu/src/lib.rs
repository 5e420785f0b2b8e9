//! Device emulators (being moved here from `tb3-sim` and motor-bridge's tests).
