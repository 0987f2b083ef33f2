//! Warnings collected in the unit tests, so that a test can check what a
//! run warned of (one logger a process: every test of the crate shares it,
//! so a test looks for its own message rather than counting them).

struct TestLogger(std::sync::Mutex<Vec<String>>);

impl log::Log for TestLogger {
    fn enabled(&self, m: &log::Metadata) -> bool {
        m.level() <= log::Level::Warn
    }
    fn log(&self, r: &log::Record) {
        if self.enabled(r.metadata())
            && let Ok(mut v) = self.0.lock()
        {
            v.push(r.args().to_string());
        }
    }
    fn flush(&self) {}
}

static LOGGER: TestLogger = TestLogger(std::sync::Mutex::new(Vec::new()));

/// Installs the collecting logger (once; later calls do nothing).
pub(crate) fn install_test_logger() {
    if log::set_logger(&LOGGER).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
}

/// Every warning collected so far, by every test of the process.
pub(crate) fn warnings() -> Vec<String> {
    LOGGER.0.lock().map(|v| v.clone()).unwrap_or_default()
}
