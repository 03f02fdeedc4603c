//! Pan sources: where each frame's pan angle (about the mount yaw) comes from.
//! A simulated sweeper, or a stepper controller on a serial port whose command
//! set lives in [`stepper_protocol`] (one place to adapt to real firmware).

use std::f64::consts::PI;
use std::fmt;
use std::io;
use std::time::Duration;

/// Limits every pan source enforces on SetSweep.
pub const MAX_AMPLITUDE_RAD: f64 = PI;
pub const MIN_PERIOD_S: f64 = 0.5;
pub const MAX_PERIOD_S: f64 = 3600.0;

#[derive(Clone, Debug, PartialEq)]
pub enum PanError {
    /// A rejected parameter: (field, value, expected).
    Invalid { field: &'static str, value: String, expected: String },
    /// The device failed.
    Device(String),
}

impl fmt::Display for PanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PanError::Invalid { field, value, expected } => {
                write!(f, "{field}: {value} is invalid (expected {expected})")
            }
            PanError::Device(m) => write!(f, "pan device: {m}"),
        }
    }
}

impl std::error::Error for PanError {}

/// Checks a sweep request against the common limits; amplitude 0 means stationary.
pub fn validate_sweep(amplitude_rad: f64, period_s: f64) -> Result<(), PanError> {
    if !(amplitude_rad.is_finite() && (0.0..=MAX_AMPLITUDE_RAD).contains(&amplitude_rad)) {
        return Err(PanError::Invalid {
            field: "amplitude_rad",
            value: amplitude_rad.to_string(),
            expected: format!("a number in 0..={MAX_AMPLITUDE_RAD:.6} rad"),
        });
    }
    let stationary = amplitude_rad == 0.0 && period_s == 0.0;
    let period_ok = period_s.is_finite() && (MIN_PERIOD_S..=MAX_PERIOD_S).contains(&period_s);
    if !(stationary || period_ok) {
        return Err(PanError::Invalid {
            field: "period_s",
            value: period_s.to_string(),
            expected: format!("a number of seconds in {MIN_PERIOD_S}..={MAX_PERIOD_S} (or 0 with amplitude 0)"),
        });
    }
    Ok(())
}

/// A source of pan angles.
pub trait PanSource: Send {
    fn name(&self) -> String;
    /// The pan angle (rad, about the mount yaw) at sensor time `t_s`.
    fn pan_at(&mut self, t_s: f64) -> Result<f64, PanError>;
    /// Commands the sweep; validated by the caller with [`validate_sweep`].
    fn set_sweep(&mut self, amplitude_rad: f64, period_s: f64, t_s: f64) -> Result<(), PanError>;
    /// (amplitude_rad, period_s)
    fn sweep(&self) -> (f64, f64);
}

/// Triangle-wave sweep (constant pan rate, as the scene format's `sweep` and
/// radarmap-sim): pan = A·(2/π)·asin(sin φ), φ advancing at 2π/period; 0 at
/// t = 0, +A at a quarter period. The phase is continuous across changes.
#[derive(Clone, Debug)]
pub struct SimulatedSweeper {
    amplitude_rad: f64,
    period_s: f64,
    phase_rad: f64,
    phase_t_s: f64,
}

impl SimulatedSweeper {
    pub fn new(amplitude_rad: f64, period_s: f64) -> Self {
        SimulatedSweeper { amplitude_rad, period_s, phase_rad: 0.0, phase_t_s: 0.0 }
    }

    fn phase_at(&self, t_s: f64) -> f64 {
        if self.period_s > 0.0 {
            self.phase_rad + 2.0 * PI * (t_s - self.phase_t_s) / self.period_s
        } else {
            self.phase_rad
        }
    }
}

impl PanSource for SimulatedSweeper {
    fn name(&self) -> String {
        "simulated".into()
    }

    fn pan_at(&mut self, t_s: f64) -> Result<f64, PanError> {
        Ok(self.amplitude_rad * std::f64::consts::FRAC_2_PI * self.phase_at(t_s).sin().asin())
    }

    fn set_sweep(&mut self, amplitude_rad: f64, period_s: f64, t_s: f64) -> Result<(), PanError> {
        self.phase_rad = self.phase_at(t_s).rem_euclid(2.0 * PI);
        self.phase_t_s = t_s;
        self.amplitude_rad = amplitude_rad;
        self.period_s = period_s;
        Ok(())
    }

    fn sweep(&self) -> (f64, f64) {
        (self.amplitude_rad, self.period_s)
    }
}

/// The stepper controller's command set, all in one place. ASCII lines
/// terminated by '\n'; every command is answered by one line, "OK ..." or
/// "ERR <reason>". NOT verified against real firmware: adapt here.
pub mod stepper_protocol {
    /// Serial settings.
    pub const BAUD: u32 = 115_200;
    /// Microsteps per output-shaft revolution (1.8° motor, 1/16 microstepping).
    pub const STEPS_PER_REV: i64 = 3200;
    /// Reply timeout.
    pub const REPLY_TIMEOUT_MS: u64 = 200;

    pub fn steps_to_rad(steps: i64) -> f64 {
        steps as f64 * 2.0 * std::f64::consts::PI / STEPS_PER_REV as f64
    }

    pub fn rad_to_steps(rad: f64) -> i64 {
        (rad / (2.0 * std::f64::consts::PI) * STEPS_PER_REV as f64).round() as i64
    }

    /// Identify: reply "OK <firmware id>".
    pub fn identify() -> String {
        "ID?\n".into()
    }
    /// Sweep ±amplitude steps about home with a full period in ms: reply "OK".
    pub fn sweep(amplitude_steps: i64, period_ms: u64) -> String {
        format!("SWEEP {amplitude_steps} {period_ms}\n")
    }
    /// Stop and hold at home: reply "OK".
    pub fn stop() -> String {
        "STOP\n".into()
    }
    /// Query the position: reply "POS <steps>".
    pub fn query_position() -> String {
        "POS?\n".into()
    }
    /// Parses a position reply.
    pub fn parse_position(line: &str) -> Option<i64> {
        line.trim().strip_prefix("POS ")?.trim().parse().ok()
    }
}

/// A line-oriented serial link (the real port or an emulation).
pub trait SerialLink: Send {
    fn write_all(&mut self, data: &[u8]) -> io::Result<()>;
    /// Reads one line (without the terminator) within `timeout`.
    fn read_line(&mut self, timeout: Duration) -> io::Result<String>;
}

/// The real serial port via the `serialport` crate.
pub struct SerialPortLink {
    port: Box<dyn serialport::SerialPort>,
    pending: Vec<u8>,
}

impl SerialPortLink {
    pub fn open(path: &str) -> io::Result<Self> {
        let port = serialport::new(path, stepper_protocol::BAUD)
            .timeout(Duration::from_millis(stepper_protocol::REPLY_TIMEOUT_MS))
            .open()
            .map_err(io::Error::other)?;
        Ok(SerialPortLink { port, pending: Vec::new() })
    }
}

impl SerialLink for SerialPortLink {
    fn write_all(&mut self, data: &[u8]) -> io::Result<()> {
        io::Write::write_all(&mut self.port, data)
    }

    fn read_line(&mut self, timeout: Duration) -> io::Result<String> {
        let deadline = std::time::Instant::now() + timeout;
        let mut byte = [0u8; 64];
        loop {
            if let Some(pos) = self.pending.iter().position(|&b| b == b'\n') {
                let line: Vec<u8> = self.pending.drain(..=pos).collect();
                return Ok(String::from_utf8_lossy(&line[..pos]).trim_end_matches('\r').to_string());
            }
            if std::time::Instant::now() >= deadline {
                return Err(io::Error::new(io::ErrorKind::TimedOut, "no reply from the stepper controller"));
            }
            match io::Read::read(&mut self.port, &mut byte) {
                Ok(n) => self.pending.extend_from_slice(&byte[..n]),
                Err(e) if e.kind() == io::ErrorKind::TimedOut => {}
                Err(e) => return Err(e),
            }
        }
    }
}

/// Stepper-controller driver: commands sweeps and reads back the position at
/// every measurement.
pub struct SerialSweeper {
    link: Box<dyn SerialLink>,
    name: String,
    amplitude_rad: f64,
    period_s: f64,
}

impl SerialSweeper {
    pub fn new(link: Box<dyn SerialLink>, name: &str) -> Result<Self, PanError> {
        let mut s = SerialSweeper { link, name: name.to_string(), amplitude_rad: 0.0, period_s: 0.0 };
        s.command(&stepper_protocol::identify())?;
        s.command(&stepper_protocol::stop())?;
        Ok(s)
    }

    fn command(&mut self, cmd: &str) -> Result<String, PanError> {
        let dev = |e: io::Error| PanError::Device(e.to_string());
        self.link.write_all(cmd.as_bytes()).map_err(dev)?;
        let reply = self.link.read_line(Duration::from_millis(stepper_protocol::REPLY_TIMEOUT_MS)).map_err(dev)?;
        if reply.starts_with("ERR") {
            return Err(PanError::Device(format!("{} -> {}", cmd.trim(), reply)));
        }
        Ok(reply)
    }
}

impl PanSource for SerialSweeper {
    fn name(&self) -> String {
        format!("serial:{}", self.name)
    }

    fn pan_at(&mut self, _t_s: f64) -> Result<f64, PanError> {
        let reply = self.command(&stepper_protocol::query_position())?;
        let steps = stepper_protocol::parse_position(&reply)
            .ok_or_else(|| PanError::Device(format!("unexpected position reply {reply:?}")))?;
        Ok(stepper_protocol::steps_to_rad(steps))
    }

    fn set_sweep(&mut self, amplitude_rad: f64, period_s: f64, _t_s: f64) -> Result<(), PanError> {
        let steps = stepper_protocol::rad_to_steps(amplitude_rad);
        if steps == 0 || period_s == 0.0 {
            self.command(&stepper_protocol::stop())?;
        } else {
            self.command(&stepper_protocol::sweep(steps, (period_s * 1000.0).round() as u64))?;
        }
        self.amplitude_rad = amplitude_rad;
        self.period_s = period_s;
        Ok(())
    }

    fn sweep(&self) -> (f64, f64) {
        (self.amplitude_rad, self.period_s)
    }
}

/// An emulated stepper controller speaking [`stepper_protocol`] (tests, demos).
/// Its time is advanced explicitly with [`EmulatedStepper::set_time`] or follows
/// the host clock.
pub struct EmulatedStepper {
    pub log: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
    clock: std::sync::Arc<std::sync::Mutex<f64>>,
    start: std::time::Instant,
    use_host_clock: bool,
    amplitude_steps: i64,
    period_ms: u64,
    sweep_t0_s: f64,
    replies: std::collections::VecDeque<String>,
}

impl EmulatedStepper {
    /// Emulation with an explicit clock handle (seconds) shared with the test.
    pub fn with_clock(clock: std::sync::Arc<std::sync::Mutex<f64>>) -> Self {
        EmulatedStepper {
            log: Default::default(),
            clock,
            start: std::time::Instant::now(),
            use_host_clock: false,
            amplitude_steps: 0,
            period_ms: 0,
            sweep_t0_s: 0.0,
            replies: Default::default(),
        }
    }

    /// Emulation following the host clock.
    pub fn host_clock() -> Self {
        let mut e = EmulatedStepper::with_clock(Default::default());
        e.use_host_clock = true;
        e
    }

    fn now_s(&self) -> f64 {
        if self.use_host_clock {
            self.start.elapsed().as_secs_f64()
        } else {
            *self.clock.lock().unwrap()
        }
    }

    /// Position in steps: a sinusoid of the commanded amplitude and period.
    pub fn position_steps(&self) -> i64 {
        if self.period_ms == 0 {
            return 0;
        }
        let t = self.now_s() - self.sweep_t0_s;
        let phase = 2.0 * PI * t / (self.period_ms as f64 / 1000.0);
        (self.amplitude_steps as f64 * phase.sin()).round() as i64
    }

    fn handle(&mut self, line: &str) -> String {
        let mut it = line.split_whitespace();
        match (it.next(), it.next(), it.next(), it.next()) {
            (Some("ID?"), None, None, None) => "OK emulated-stepper 1.0".into(),
            (Some("STOP"), None, None, None) => {
                self.amplitude_steps = 0;
                self.period_ms = 0;
                "OK".into()
            }
            (Some("POS?"), None, None, None) => format!("POS {}", self.position_steps()),
            (Some("SWEEP"), Some(a), Some(p), None) => match (a.parse::<i64>(), p.parse::<u64>()) {
                (Ok(a), Ok(p)) if a > 0 && p > 0 => {
                    self.amplitude_steps = a;
                    self.period_ms = p;
                    self.sweep_t0_s = self.now_s();
                    "OK".into()
                }
                _ => "ERR bad arguments".into(),
            },
            _ => "ERR unknown command".into(),
        }
    }
}

impl SerialLink for EmulatedStepper {
    fn write_all(&mut self, data: &[u8]) -> io::Result<()> {
        let text = String::from_utf8_lossy(data).to_string();
        for line in text.split_terminator('\n') {
            self.log.lock().unwrap().push(line.to_string());
            let reply = self.handle(line.trim());
            self.replies.push_back(reply);
        }
        Ok(())
    }

    fn read_line(&mut self, _timeout: Duration) -> io::Result<String> {
        self.replies
            .pop_front()
            .ok_or_else(|| io::Error::new(io::ErrorKind::TimedOut, "no reply from the stepper controller"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simulated_sweeper_is_continuous_across_changes() {
        let mut s = SimulatedSweeper::new(1.0, 4.0);
        assert!((s.pan_at(1.0).unwrap() - 1.0).abs() < 1e-12);
        let before = s.pan_at(2.5).unwrap();
        s.set_sweep(1.0, 8.0, 2.5).unwrap();
        assert!((s.pan_at(2.5).unwrap() - before).abs() < 1e-12);
    }

    #[test]
    fn sweep_limits_name_the_field() {
        let e = validate_sweep(4.0, 6.0).unwrap_err().to_string();
        assert!(e.starts_with("amplitude_rad: 4 is invalid (expected"), "{e}");
        let e = validate_sweep(1.0, 0.1).unwrap_err().to_string();
        assert!(e.starts_with("period_s:"), "{e}");
        validate_sweep(0.0, 0.0).unwrap();
        assert!(validate_sweep(f64::NAN, 6.0).is_err());
    }
}
