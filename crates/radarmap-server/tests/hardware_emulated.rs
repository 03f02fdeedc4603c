//! The spidev front end against an emulated SPI device, and the serial
//! sweeper against an emulated stepper controller.

use radarmap_core::{Pattern, SensorConfig};
use radarmap_server::frontend::spi::*;
use radarmap_server::frontend::{AcquireRequest, FrontEnd};
use radarmap_server::pan::{stepper_protocol, EmulatedStepper, PanSource, SerialSweeper};
use std::sync::{Arc, Mutex};

#[test]
fn table_4_1_register_writes() {
    let dds = EmulatedSpi::new(|| 0);
    let adc = EmulatedSpi::new(|| 0);
    let mut fe = SpiFrontEnd::new(Box::new(dds.clone()), Box::new(adc.clone()));
    let c = SensorConfig::default(); // Table 4.1: SLOPE 128, NINCR 512, BW 250 MHz, FSTART 1920
    fe.configure(&c).unwrap();
    let w = dds.writes.lock().unwrap().clone();
    let reg = |name: &str| ORION_DDS_REGISTERS.iter().find(|r| r.name == name).unwrap();
    let frame = |name: &str, v: u32| register_frame(reg(name), v);
    // eq. 4.1: 50e6 · 1920 / 2^13 = 11.71875 MHz at the DDS, ×2048 = 24.000 GHz.
    assert_eq!(register_value(reg("FSTART"), &c), 1920);
    // eq. 4.2 gives 0.0996 LSB for 250 MHz / 512 increments; clamped to 1 (see docs).
    assert_eq!(register_value(reg("STEP"), &c), 1);
    assert_eq!(register_value(reg("NINCR"), &c), 512); // eq. 4.3
    assert_eq!(register_value(reg("SLOPE"), &c), 128); // eq. 4.4: 2.56 µs per increment
    assert_eq!(
        w,
        vec![
            frame("CONTROL", CONTROL_STOP),
            frame("FSTART", 1920),
            frame("STEP", 1),
            frame("NINCR", 512),
            frame("SLOPE", 128),
            frame("CONTROL", CONTROL_PATTERN_SAW),
        ]
    );
    // Byte layout: address, then the value MSB first.
    assert_eq!(w[1], vec![0x01, 0x07, 0x80]);
    assert_eq!(w[3], vec![0x03, 0x02, 0x00]);
    assert_eq!(w[4], vec![0x04, 0x00, 0x80]);
    // Triangle pattern.
    dds.writes.lock().unwrap().clear();
    fe.configure(&SensorConfig { pattern: Pattern::Triangle, ..c.clone() }).unwrap();
    assert_eq!(dds.writes.lock().unwrap().last().unwrap(), &frame("CONTROL", CONTROL_PATTERN_TRIANGLE));
    // A larger sweep per increment gives a real STEP value: 12.5 MHz/LSB at RF.
    let wide = SensorConfig { nincr: 10, bw_mhz: 250.0, ..c };
    assert_eq!(register_value(reg("STEP"), &wide), 2);
    let step_rf_hz: f64 = 50e6 / 8192.0 * 2048.0;
    assert!((step_rf_hz - 12.5e6).abs() < 1.0);
}

#[test]
fn every_measurement_restarts_the_modulation_and_reads_samples_times_divisor_frames() {
    let dds = EmulatedSpi::new(|| 0);
    // The ADC serves a ramp of codes so decimation by averaging is checkable.
    let counter = Arc::new(Mutex::new(0i32));
    let c2 = counter.clone();
    let adc = EmulatedSpi::new(move || {
        let mut k = c2.lock().unwrap();
        *k += 1;
        ((*k - 1) % 8 * 100 - 400) as i16 // groups of 8: -400,-300,...,300 -> mean -50
    });
    let mut fe = SpiFrontEnd::new(Box::new(dds.clone()), Box::new(adc.clone()));
    let c = SensorConfig::default();
    fe.configure(&c).unwrap();
    dds.writes.lock().unwrap().clear();
    let mut buf = Vec::new();
    for seq in 1..=3 {
        fe.acquire(&AcquireRequest { seq, t_s: 0.0, pan_rad: 0.0 }, &mut buf).unwrap();
        assert_eq!(buf.len(), 288);
        assert!(buf.iter().all(|&v| v == -50), "{:?}", &buf[..4]);
    }
    let w = dds.writes.lock().unwrap().clone();
    assert_eq!(w, vec![restart_frame(&c); 3]);
    assert_eq!(restart_frame(&c), vec![0x00, (CONTROL_PATTERN_SAW | CONTROL_START) as u8]);
    assert_eq!(*adc.reads.lock().unwrap(), vec![288 * 8 * 2; 3], "288 samples × divisor 8, 16-bit frames");
}

#[test]
fn adc121s101_frames_decode_to_signed_codes() {
    assert_eq!(decode_adc_frame(0x08, 0x00), 0); // mid-scale 2048
    assert_eq!(decode_adc_frame(0x00, 0x00), -2048);
    assert_eq!(decode_adc_frame(0x0F, 0xFF), 2047);
    // The 4 leading bits are not data.
    assert_eq!(decode_adc_frame(0xF8, 0x00), 0);
    for code in [-2048i16, -1, 0, 1, 1234, 2047] {
        let [hi, lo] = encode_adc_frame(code);
        assert_eq!(decode_adc_frame(hi, lo), code);
    }
    assert_eq!(ADC_SPI_HZ, 9_440_000);
}

#[test]
fn serial_sweeper_commands_and_reads_back_the_pan() {
    let clock = Arc::new(Mutex::new(0.0f64));
    let emu = EmulatedStepper::with_clock(clock.clone());
    let log = emu.log.clone();
    let mut s = SerialSweeper::new(Box::new(emu), "emulated").unwrap();
    assert_eq!(*log.lock().unwrap(), vec!["ID?", "STOP"]);
    assert_eq!(s.pan_at(0.0).unwrap(), 0.0);
    let amp = 70f64.to_radians();
    s.set_sweep(amp, 6.0, 0.0).unwrap();
    let steps = stepper_protocol::rad_to_steps(amp);
    assert_eq!(log.lock().unwrap().last().unwrap(), &format!("SWEEP {steps} 6000"));
    *clock.lock().unwrap() = 1.5; // quarter period: full amplitude
    let p = s.pan_at(1.5).unwrap();
    assert!((p - amp).abs() < 2.0 * std::f64::consts::PI / 3200.0, "{p} vs {amp}");
    *clock.lock().unwrap() = 4.5;
    assert!((s.pan_at(4.5).unwrap() + amp).abs() < 0.01);
    assert_eq!(s.sweep(), (amp, 6.0));
    s.set_sweep(0.0, 0.0, 5.0).unwrap();
    assert_eq!(log.lock().unwrap().last().unwrap(), "STOP");
    assert_eq!(s.pan_at(5.0).unwrap(), 0.0);
    assert!(log.lock().unwrap().iter().filter(|l| *l == "POS?").count() >= 4);
}

#[test]
fn serial_sweeper_reports_device_errors() {
    struct Dead;
    impl radarmap_server::pan::SerialLink for Dead {
        fn write_all(&mut self, _d: &[u8]) -> std::io::Result<()> {
            Ok(())
        }
        fn read_line(&mut self, _t: std::time::Duration) -> std::io::Result<String> {
            Err(std::io::Error::new(std::io::ErrorKind::TimedOut, "no reply"))
        }
    }
    let e = SerialSweeper::new(Box::new(Dead), "dead").err().unwrap();
    assert!(e.to_string().contains("no reply"));
}
