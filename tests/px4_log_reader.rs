//! The PX4 log reader on logs assembled here, message by message, with known timestamps
//! and values: the alignment rule (each topic's latest sample at or before a row, no
//! sample invented), the time origin, the motor maps, and the messages for a missing
//! topic, a dropout, a truncated file and a file that is not a ULog.

use std::path::PathBuf;

use rotor_ftc::airframe::{file::from_toml_str, Airframe};
use rotor_ftc::identification::px4_log::{read_px4_log, read_ulog_parameters, Px4LogError};
use rotor_ftc::identification::ulog::{Format, UlogWriter};

const START: u64 = 7_000_000;

fn scratch(name: &str, bytes: &[u8]) -> PathBuf {
    let p = std::env::temp_dir().join(format!("rotor-ftc-px4log-{}-{name}", std::process::id()));
    std::fs::write(&p, bytes).unwrap();
    p
}

fn f32s(b: &mut Vec<u8>, v: &[f64]) {
    for x in v {
        b.extend_from_slice(&(*x as f32).to_le_bytes());
    }
}

/// A log: gyro every 4 ms from START (value x = k), attitude every 10 ms from START + 2 ms
/// (yaw = j · 0.01 rad), velocity every 20 ms from START + 1 ms (vx = j), motors every
/// 5 ms from START + 3 ms (control = 0.01 j). The attitude messages are written after all
/// the others (a logger's buffers need not interleave topics in time).
fn synthetic(with_attitude: bool, dropout: bool, motors: &str) -> Vec<u8> {
    let mut w = UlogWriter::new(Vec::new(), START).unwrap();
    for f in [
        "vehicle_angular_velocity:uint64_t timestamp;uint64_t timestamp_sample;float[3] xyz;float[3] xyz_derivative;",
        "vehicle_attitude:uint64_t timestamp;uint64_t timestamp_sample;float[4] q;float[4] delta_q_reset;uint8_t quat_reset_counter;uint8_t[7] _padding0;",
        "vehicle_local_position:uint64_t timestamp;uint64_t timestamp_sample;bool xy_valid;bool z_valid;bool v_xy_valid;bool v_z_valid;float x;float y;float z;float vx;float vy;float vz;",
        "actuator_motors:uint64_t timestamp;uint64_t timestamp_sample;float[12] control;uint16_t reversible_flags;",
        "actuator_outputs:uint64_t timestamp;uint32_t noutputs;float[16] output;",
    ] {
        w.format(&Format::parse(f).unwrap()).unwrap();
    }
    w.parameter_float("THR_MDL_FAC", 1.0).unwrap();
    w.parameter_int("PWM_MAIN_MIN", 1100).unwrap();
    w.parameter_int("PWM_MAIN_MAX", 1900).unwrap();
    w.add_logged(0, 0, "vehicle_angular_velocity").unwrap();
    w.add_logged(0, 1, "vehicle_attitude").unwrap();
    w.add_logged(0, 2, "vehicle_local_position").unwrap();
    w.add_logged(0, 3, "actuator_motors").unwrap();
    w.add_logged(0, 4, "actuator_outputs").unwrap();
    // A second instance of the gyro topic: not read.
    w.add_logged(1, 9, "vehicle_angular_velocity").unwrap();
    for k in 0..50u64 {
        let ts = START + 4000 * k;
        let mut b = Vec::new();
        b.extend_from_slice(&ts.to_le_bytes());
        b.extend_from_slice(&ts.to_le_bytes());
        f32s(&mut b, &[k as f64, 0.5, -0.25, 9.0, 9.0, 9.0]);
        w.data(0, &b).unwrap();
        let mut b2 = b.clone();
        b2[16..20].copy_from_slice(&1000f32.to_le_bytes());
        w.data(9, &b2).unwrap();
        if dropout && k == 20 {
            w.dropout(150).unwrap();
        }
    }
    for j in 0..10u64 {
        let ts = START + 1000 + 20_000 * j;
        let mut b = Vec::new();
        b.extend_from_slice(&ts.to_le_bytes());
        b.extend_from_slice(&ts.to_le_bytes());
        b.extend_from_slice(&[1, 1, 1, 1]);
        f32s(&mut b, &[0.0, 0.0, 0.0, j as f64, 2.0, -1.0]);
        w.data(2, &b).unwrap();
    }
    for j in 0..40u64 {
        let ts = START + 3000 + 5000 * j;
        let mut b = Vec::new();
        b.extend_from_slice(&ts.to_le_bytes());
        b.extend_from_slice(&ts.to_le_bytes());
        let mut c = [f64::NAN; 12];
        c[..4].copy_from_slice(&[0.01 * j as f64, 0.25, 0.64, 1.0]);
        f32s(&mut b, &c);
        b.extend_from_slice(&0u16.to_le_bytes());
        if motors.contains("motors") {
            w.data(3, &b).unwrap();
        }
        let mut o = Vec::new();
        o.extend_from_slice(&ts.to_le_bytes());
        o.extend_from_slice(&4u32.to_le_bytes());
        let mut p = [0.0; 16];
        p[..4].copy_from_slice(&[1500.0, 1100.0, 1900.0, 1000.0]);
        f32s(&mut o, &p);
        if motors.contains("outputs") {
            w.data(4, &o).unwrap();
        }
    }
    if with_attitude {
        for j in 0..20u64 {
            let ts = START + 2000 + 10_000 * j;
            let yaw = 0.01 * j as f64;
            let mut b = Vec::new();
            b.extend_from_slice(&ts.to_le_bytes());
            b.extend_from_slice(&ts.to_le_bytes());
            f32s(&mut b, &[(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin(), 1.0, 0.0, 0.0, 0.0]);
            b.extend_from_slice(&[0; 8]);
            w.data(1, &b).unwrap();
        }
    }
    w.finish().unwrap()
}

fn quad(motor: &str) -> Airframe {
    let mut s = format!(
        "mass = 1.0\ninertia = [0.01, 0.01, 0.02]\nthrust_coefficient = 1e-5\ntorque_coefficient = 1e-7\nmax_speed = 1000.0\n{motor}\n"
    );
    for (x, y, spin) in [(1.0, 1.0, "ccw"), (-1.0, -1.0, "ccw"), (1.0, -1.0, "cw"), (-1.0, 1.0, "cw")] {
        s += &format!("[[rotor]]\nposition = [{x}, {y}, 0.0]\nspin = \"{spin}\"\n");
    }
    from_toml_str(&s, "quad.toml").unwrap()
}

#[test]
fn each_row_holds_every_topics_latest_sample_not_after_it() {
    let path = scratch("align.ulg", &synthetic(true, false, "motors"));
    let f = read_px4_log(path.to_str().unwrap(), &quad("")).unwrap();
    assert_eq!(f.rate_topic, "vehicle_angular_velocity");
    // Gyro k at 4k ms; attitude from 2 ms, velocity from 1 ms, motors from 3 ms: rows
    // k = 0 (t = 0) lacks all three and is left out; k = 1 (4 ms) has each.
    assert_eq!(f.rows_before_all_topics, 1);
    assert_eq!(f.rows.len(), 49);
    for (r, k) in f.rows.iter().zip(1u64..) {
        let t_us = 4000 * k;
        assert!((r.t - t_us as f64 * 1e-6).abs() < 1e-12, "t = {} for k = {k}", r.t);
        assert_eq!(r.omega.x, k as f64, "instance 0 only, and no interpolation");
        // Latest attitude at or before t: j = floor((t − 2 ms) / 10 ms); at t = 12 ms
        // (k = 3) the attitude stamped 12 ms itself.
        let j = (t_us - 2000) / 10_000;
        let yaw = r.rotation[(1, 0)].atan2(r.rotation[(0, 0)]);
        assert!((yaw - 0.01 * j as f64).abs() < 1e-6, "k {k}: yaw {yaw}, expected sample {j}");
        let jv = (t_us - 1000) / 20_000;
        assert_eq!(r.velocity.x, jv as f64, "k {k}");
        assert_eq!((r.velocity.y, r.velocity.z), (2.0, -1.0));
        assert_eq!(r.specific_force, None);
        // actuator_motors, normalized by default: THR_MDL_FAC = 1 (the log's) so
        // ω = max_speed · √u; the latest at or before t: j = floor((t − 3 ms) / 5 ms).
        let jm = (t_us - 3000) / 5000;
        let s = &f.speeds[4 * (k as usize - 1)..4 * k as usize];
        assert!((s[0] - 1000.0 * (0.01 * jm as f64).sqrt()).abs() < 1e-3, "k {k}: {s:?}");
        assert!((s[1] - 500.0).abs() < 1e-3 && (s[2] - 800.0).abs() < 1e-3 && (s[3] - 1000.0).abs() < 1e-3);
    }
    assert_eq!(f.motor_topic, Some("actuator_motors"));
    assert_eq!(f.start_timestamp, START);
    assert_eq!(f.dropouts, []);
    assert_eq!(f.truncated, None);
    assert_eq!(f.parameters.get("PWM_MAIN_MIN"), Some(&1100.0));
}

#[test]
fn pwm_outputs_go_through_the_motor_table_and_its_defaults_from_the_log() {
    let path = scratch("pwm.ulg", &synthetic(true, false, "outputs"));
    let table = "[motor]\ninput = \"pwm\"\ndeadband = 0.1\nspeed_offset = 100.0\nspeed_per_unit = 800.0\noutputs = [2, 1, 3, 4]\n";
    let f = read_px4_log(path.to_str().unwrap(), &quad(table)).unwrap();
    assert_eq!(f.motor_topic, Some("actuator_outputs"));
    // PWM_MAIN_MIN/MAX = 1100/1900 from the log. Channel 2 (1100 µs, y = 0) drives rotor 1:
    // in the deadband, 0; channel 1 (1500 µs, y = 0.5) rotor 2: 100 + 400; channel 3
    // (1900, y = 1): 900; channel 4 (1000 µs, below the range): 0.
    assert_eq!(&f.speeds[..4], &[0.0, 500.0, 900.0, 0.0]);
    // Without a table, µs are not read: the decision stays off and says why.
    let f = read_px4_log(path.to_str().unwrap(), &quad("")).unwrap();
    assert!(f.speeds.is_empty());
    assert_eq!(
        f.motors_off.as_deref(),
        Some("the log has actuator_outputs (µs) but the airframe has no [motor] table to turn them into speeds")
    );
    // A table that asks for the other topic is an error naming it.
    let e = read_px4_log(path.to_str().unwrap(), &quad("[motor]\ninput = \"normalized\"\n")).unwrap_err();
    assert!(e.to_string().ends_with("says input = \"normalized\" but the log has no actuator_motors topic"), "{e}");
}

#[test]
fn a_missing_topic_a_dropout_a_cut_file_and_a_stranger_each_have_their_message() {
    let p = scratch("noatt.ulg", &synthetic(false, false, "motors"));
    let e = read_px4_log(p.to_str().unwrap(), &quad("")).unwrap_err();
    assert!(matches!(e, Px4LogError::MissingTopic { .. }), "{e:?}");
    assert_eq!(
        e.to_string(),
        format!(
            "{}: no `vehicle_attitude` samples in the log; expected them for the attitude (topics with samples: \
             vehicle_angular_velocity, vehicle_local_position, actuator_motors)",
            p.display()
        )
    );
    let bytes = synthetic(true, true, "motors");
    let p = scratch("drop.ulg", &bytes);
    let f = read_px4_log(p.to_str().unwrap(), &quad("")).unwrap();
    assert_eq!(f.dropouts.len(), 1);
    assert!(
        (f.dropouts[0].t - 0.080).abs() < 1e-9 && (f.dropouts[0].duration - 0.15).abs() < 1e-12,
        "{:?}",
        f.dropouts
    );
    // Cut 10 bytes into the last message: everything before it is read.
    let whole = read_px4_log(scratch("whole.ulg", &bytes).to_str().unwrap(), &quad("")).unwrap();
    let cut = scratch("cut.ulg", &bytes[..bytes.len() - 10]);
    let f = read_px4_log(cut.to_str().unwrap(), &quad("")).unwrap();
    let c = f.truncated.expect("the cut is reported");
    assert!(c.offset > 0 && c.offset < bytes.len() as u64 - 10);
    // The last attitude sample (at 192 ms) is lost: rows from then on hold the previous one.
    let last = f.rows.last().unwrap();
    let yaw = last.rotation[(1, 0)].atan2(last.rotation[(0, 0)]);
    assert!((yaw - 0.18).abs() < 1e-6, "{yaw}");
    assert_eq!(f.rows.len(), whole.rows.len());
    let e = read_px4_log(scratch("csv.ulg", b"t,wx\n0,1\n").to_str().unwrap(), &quad("")).unwrap_err();
    assert!(e.to_string().contains("not a ULog file: expected the bytes `ULog` 01 12 35 at the start"), "{e}");
    // Parameters alone (for import-px4).
    let params = read_ulog_parameters(p.to_str().unwrap()).unwrap();
    assert_eq!(params.get("THR_MDL_FAC"), Some(&1.0));
}
