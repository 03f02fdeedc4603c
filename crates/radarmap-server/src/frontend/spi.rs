//! The Orion hardware over Linux SPI (`spidev`): DDS register writes computed
//! from the configuration by eq. 4.1–4.4, and ADC121S101 sample reads.
//!
//! **Not yet run on hardware.** The register layout below ([`ORION_DDS_REGISTERS`])
//! is the one place to complete from the Orion hardware reference manual:
//! addresses, widths and the frame format are placeholders marked
//! `verified: false`; the register *values* follow the thesis equations.
//! Tested against [`EmulatedSpi`], which records writes and serves samples.

use super::{AcquireMeta, AcquireRequest, FrontEnd, FrontEndError};
use radarmap_core::constants::{ADC_BASE_RATE_SPS, DDS_CLOCK_HZ, DDS_REGISTER_SCALE, PLL_MULTIPLIER};
use radarmap_core::{Pattern, SensorConfig};
use std::io;
use std::sync::{Arc, Mutex};

/// One SPI device node (one chip select).
pub trait SpiPort: Send {
    /// Half-duplex write of one frame (chip select held for the whole slice).
    fn write(&mut self, tx: &[u8]) -> io::Result<()>;
    /// Clocks `rx.len()` bytes in (MOSI held low).
    fn read(&mut self, rx: &mut [u8]) -> io::Result<()>;
}

/// How a DDS register gets its value from the configuration.
#[derive(Clone, Copy)]
pub enum Encode {
    /// CONTROL: pattern bits; `start` adds the restart bit.
    Control,
    /// FSTART: eq. 4.1 inverted, F_start = 50 MHz · FSTART / 2^13 at the DDS.
    Fstart,
    /// STEP: eq. 4.2 inverted from BW / NINCR at the DDS (see the STEP note in
    /// radarmap-core: one LSB is 12.5 MHz at RF, so Table 4.1 rounds to 0; the
    /// value is clamped to ≥ 1 so the DDS sweeps at all).
    Step,
    /// NINCR: eq. 4.3, the register is the increment count.
    Nincr,
    /// SLOPE: eq. 4.4, T_base = 20 ns · SLOPE.
    Slope,
}

/// One row of the Orion DDS register table.
#[derive(Clone, Copy)]
pub struct DdsRegister {
    pub name: &'static str,
    /// Address byte sent first in the frame.
    pub address: u8,
    /// Register width (bits); the value is sent MSB first in width/8 bytes.
    pub width_bits: u8,
    pub encode: Encode,
    /// False until checked against the hardware reference manual.
    pub verified: bool,
}

/// THE Orion DDS register layout: complete and verify from the hardware
/// reference manual. Registers are written in this order on configure; the
/// CONTROL register is written first with the stop value, last with the pattern.
pub const ORION_DDS_REGISTERS: &[DdsRegister] = &[
    DdsRegister { name: "CONTROL", address: 0x00, width_bits: 8, encode: Encode::Control, verified: false },
    DdsRegister { name: "FSTART", address: 0x01, width_bits: 16, encode: Encode::Fstart, verified: false },
    DdsRegister { name: "STEP", address: 0x02, width_bits: 16, encode: Encode::Step, verified: false },
    DdsRegister { name: "NINCR", address: 0x03, width_bits: 16, encode: Encode::Nincr, verified: false },
    DdsRegister { name: "SLOPE", address: 0x04, width_bits: 16, encode: Encode::Slope, verified: false },
];

/// CONTROL register bits (placeholders, unverified).
pub const CONTROL_STOP: u32 = 0x00;
pub const CONTROL_PATTERN_SAW: u32 = 0x01;
pub const CONTROL_PATTERN_TRIANGLE: u32 = 0x02;
/// Restart the modulation cycle (written before every measurement).
pub const CONTROL_START: u32 = 0x80;

/// ADC121S101 frame: 16 SCLK cycles per sample, 4 leading zeros then the 12
/// data bits MSB first, straight binary (0…4095, mid-scale 2048).
pub const ADC_FRAME_BYTES: usize = 2;
pub const ADC_DATA_SHIFT: u32 = 0;
pub const ADC_DATA_MASK: u16 = 0x0FFF;
pub const ADC_MID_SCALE: i32 = 2048;
/// SPI clock giving 590 ksps with 16-bit frames.
pub const ADC_SPI_HZ: u32 = (ADC_BASE_RATE_SPS as u32) * 16;
/// DDS SPI clock (conservative; unverified).
pub const DDS_SPI_HZ: u32 = 1_000_000;

/// The value of one register for `config` by eq. 4.1–4.4.
pub fn register_value(reg: &DdsRegister, config: &SensorConfig) -> u32 {
    match reg.encode {
        Encode::Control => match config.pattern {
            Pattern::Saw => CONTROL_PATTERN_SAW,
            Pattern::Triangle => CONTROL_PATTERN_TRIANGLE,
        },
        Encode::Fstart => config.fstart,
        Encode::Step => {
            let step_dds_hz = config.bandwidth_hz() / PLL_MULTIPLIER / config.nincr as f64;
            ((step_dds_hz * DDS_REGISTER_SCALE / DDS_CLOCK_HZ).round() as u32).max(1)
        }
        Encode::Nincr => config.nincr,
        Encode::Slope => config.slope,
    }
}

/// The SPI frame writing `value` into `reg`: address byte, then the value MSB first.
pub fn register_frame(reg: &DdsRegister, value: u32) -> Vec<u8> {
    let n = (reg.width_bits as usize).div_ceil(8);
    let mut f = Vec::with_capacity(1 + n);
    f.push(reg.address);
    for i in (0..n).rev() {
        f.push((value >> (8 * i)) as u8);
    }
    f
}

fn control() -> &'static DdsRegister {
    ORION_DDS_REGISTERS.iter().find(|r| r.name == "CONTROL").expect("CONTROL in the table")
}

/// Every frame configure() writes for `config`, in order.
pub fn configuration_frames(config: &SensorConfig) -> Vec<Vec<u8>> {
    let mut frames = vec![register_frame(control(), CONTROL_STOP)];
    for reg in ORION_DDS_REGISTERS.iter().filter(|r| !matches!(r.encode, Encode::Control)) {
        frames.push(register_frame(reg, register_value(reg, config)));
    }
    frames.push(register_frame(control(), register_value(control(), config)));
    frames
}

/// The frame that restarts the modulation before a measurement.
pub fn restart_frame(config: &SensorConfig) -> Vec<u8> {
    register_frame(control(), register_value(control(), config) | CONTROL_START)
}

/// Decodes one ADC121S101 frame (big-endian on the wire) into a signed code.
pub fn decode_adc_frame(hi: u8, lo: u8) -> i16 {
    let word = u16::from_be_bytes([hi, lo]);
    (((word >> ADC_DATA_SHIFT) & ADC_DATA_MASK) as i32 - ADC_MID_SCALE) as i16
}

/// Encodes a signed code as the ADC would send it (emulation).
pub fn encode_adc_frame(code: i16) -> [u8; 2] {
    let v = ((code as i32 + ADC_MID_SCALE).clamp(0, 4095) as u16 & ADC_DATA_MASK) << ADC_DATA_SHIFT;
    v.to_be_bytes()
}

/// The hardware front end: DDS and ADC on two SPI device nodes.
pub struct SpiFrontEnd {
    dds: Box<dyn SpiPort>,
    adc: Box<dyn SpiPort>,
    config: SensorConfig,
    raw_bytes: Vec<u8>,
}

impl SpiFrontEnd {
    pub fn new(dds: Box<dyn SpiPort>, adc: Box<dyn SpiPort>) -> Self {
        SpiFrontEnd { dds, adc, config: SensorConfig::default(), raw_bytes: Vec::new() }
    }

    /// Opens the Linux spidev nodes (e.g. /dev/spidev1.0 for the DDS, /dev/spidev1.1 for the ADC).
    #[cfg(target_os = "linux")]
    pub fn open(dds_path: &str, adc_path: &str) -> io::Result<Self> {
        Ok(SpiFrontEnd::new(
            Box::new(linux::SpidevPort::open(dds_path, DDS_SPI_HZ)?),
            Box::new(linux::SpidevPort::open(adc_path, ADC_SPI_HZ)?),
        ))
    }
}

impl FrontEnd for SpiFrontEnd {
    fn name(&self) -> String {
        "spidev".into()
    }

    fn configure(&mut self, config: &SensorConfig) -> Result<(), FrontEndError> {
        for frame in configuration_frames(config) {
            self.dds.write(&frame)?;
        }
        self.config = config.clone();
        Ok(())
    }

    fn acquire(&mut self, _req: &AcquireRequest, buf: &mut Vec<i16>) -> Result<AcquireMeta, FrontEndError> {
        let divisor = self.config.divisor as usize;
        let samples = self.config.samples as usize;
        let raw = samples * divisor;
        // Each measurement restarts the modulation: sampling is synchronous with the ramps.
        self.dds.write(&restart_frame(&self.config))?;
        self.raw_bytes.resize(raw * ADC_FRAME_BYTES, 0);
        self.adc.read(&mut self.raw_bytes)?;
        // Decimate by averaging each group of `divisor` samples at 590 ksps.
        buf.clear();
        buf.reserve(samples);
        for group in self.raw_bytes.chunks_exact(ADC_FRAME_BYTES * divisor) {
            let sum: i32 = group.chunks_exact(2).map(|b| decode_adc_frame(b[0], b[1]) as i32).sum();
            buf.push((sum as f64 / divisor as f64).round() as i16);
        }
        Ok(AcquireMeta::default())
    }

    fn nominal_rate_hz(&self, _config: &SensorConfig) -> Option<f64> {
        None // the SPI read itself takes the acquisition time
    }
}

/// A recording stand-in for the spidev handles: one per chip select. Writes
/// are logged; reads are served from a sample source (codes at 590 ksps).
#[derive(Clone)]
pub struct EmulatedSpi {
    pub writes: Arc<Mutex<Vec<Vec<u8>>>>,
    pub reads: Arc<Mutex<Vec<usize>>>,
    source: Arc<Mutex<Box<dyn FnMut() -> i16 + Send>>>,
}

impl EmulatedSpi {
    pub fn new(source: impl FnMut() -> i16 + Send + 'static) -> Self {
        EmulatedSpi {
            writes: Default::default(),
            reads: Default::default(),
            source: Arc::new(Mutex::new(Box::new(source))),
        }
    }
}

impl SpiPort for EmulatedSpi {
    fn write(&mut self, tx: &[u8]) -> io::Result<()> {
        self.writes.lock().unwrap().push(tx.to_vec());
        Ok(())
    }

    fn read(&mut self, rx: &mut [u8]) -> io::Result<()> {
        if !rx.len().is_multiple_of(ADC_FRAME_BYTES) {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, "ADC reads are whole 16-bit frames"));
        }
        self.reads.lock().unwrap().push(rx.len());
        let mut src = self.source.lock().unwrap();
        for chunk in rx.chunks_exact_mut(2) {
            chunk.copy_from_slice(&encode_adc_frame(src()));
        }
        Ok(())
    }
}

#[cfg(target_os = "linux")]
mod linux {
    use super::SpiPort;
    use spidev::{SpiModeFlags, Spidev, SpidevOptions, SpidevTransfer};
    use std::io::{self, Write};

    pub struct SpidevPort {
        dev: Spidev,
    }

    impl SpidevPort {
        pub fn open(path: &str, speed_hz: u32) -> io::Result<Self> {
            let mut dev = Spidev::open(path)?;
            let options =
                SpidevOptions::new().bits_per_word(8).max_speed_hz(speed_hz).mode(SpiModeFlags::SPI_MODE_0).build();
            dev.configure(&options)?;
            Ok(SpidevPort { dev })
        }
    }

    impl SpiPort for SpidevPort {
        fn write(&mut self, tx: &[u8]) -> io::Result<()> {
            self.dev.write_all(tx)
        }

        fn read(&mut self, rx: &mut [u8]) -> io::Result<()> {
            // spidev caps one transfer at the kernel's bufsiz (4096 by default):
            // chunks of whole frames, submitted in one ioctl so the sampling
            // clock runs on between them.
            let mut transfers: Vec<SpidevTransfer> = rx.chunks_mut(4096).map(SpidevTransfer::read).collect();
            self.dev.transfer_multiple(&mut transfers)
        }
    }
}
