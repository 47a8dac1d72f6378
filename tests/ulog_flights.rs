//! `simulate` writes `flight_log.ulg` beside `flight_log.csv` (a scenario's `[ulog]`
//! table); the reader gives back the CSV's values at the same instants, at 1000, 250 and
//! 100 Hz with jittered steps; and `identify` on the ULog at 1 kHz, 250 Hz and 100 Hz
//! (steps jittered by ±30 %) names the faulty rotor within 0.1 s, and nothing on the
//! flight without the fault.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use rotor_ftc::airframe::{file, presets, Airframe};
use rotor_ftc::identification::px4_log::read_px4_log;
use rotor_ftc::identification::ulog::{Message, UlogReader};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rotor-ftc-ulog-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The X8 hovering under §4's noise, delays and mismatch, `[ulog]` as given, with a loss
/// on rotor 1 (α = 0.4) at `fault` s if given; returns the output folder.
fn simulate(name: &str, step: f64, duration: f64, ulog: &str, fault: Option<f64>) -> PathBuf {
    let dir = scratch(name);
    let mut scenario = format!(
        "airframe = \"x8-octorotor\"\nduration = {duration}\nstep = {step}\nseed = 3\n\
         [trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -2.0]\nyaw_deg = 0.0\n[ulog]\n{ulog}\n"
    );
    if let Some(time) = fault {
        scenario += &format!("[[fault]]\nrotor = 1\nalpha = 0.4\ntime = {time}\n");
    }
    let path = dir.join("s.toml");
    std::fs::write(&path, scenario).unwrap();
    let o = bin().arg("simulate").arg(&path).arg("--no-ftc").arg("--out").arg(dir.join("out")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    dir.join("out")
}

/// `flight_log.csv`: its columns and its rows keyed by time in µs.
fn csv(out: &Path) -> (Vec<String>, HashMap<u64, Vec<f64>>) {
    let text = std::fs::read_to_string(out.join("flight_log.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            ((v[0] * 1e6).round() as u64, v)
        })
        .collect();
    (header, rows)
}

/// The timestamps (µs since the log's start) of instance 0 of `topic`, in file order.
fn times(path: &Path, topic: &str) -> Vec<u64> {
    let mut r = UlogReader::open(path.to_str().unwrap()).unwrap();
    let start = r.start_timestamp();
    let mut id = None;
    let mut out = Vec::new();
    while let Some(m) = r.next_message().unwrap() {
        match m {
            Message::AddLogged { multi_id: 0, msg_id, topic: t } if t == topic => id = Some(msg_id),
            Message::Data { msg_id, data } if Some(msg_id) == id => {
                out.push(u64::from_le_bytes(data[..8].try_into().unwrap()) - start)
            }
            _ => {}
        }
    }
    out
}

/// The latest of `times` at or before `t`.
fn latest(times: &[u64], t: u64) -> u64 {
    *times.iter().filter(|&&x| x <= t).max().expect("a sample at or before the row")
}

fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 2e-6 * b.abs().max(1.0), "{what}: {a} against the CSV's {b}");
}

/// The X8 preset with a `[motor]` table reading simulate's `actuator_outputs`
/// (1000 + 1000 u µs, u = ω / max_speed).
fn x8_pwm() -> Airframe {
    let x8 = presets::by_name("x8-octorotor").unwrap();
    let max = x8.rotors()[0].max_speed.unwrap();
    let text = file::to_toml_string(&x8)
        + &format!("\n[motor]\ninput = \"pwm\"\nspeed_offset = 0.0\nspeed_per_unit = {max:?}\n");
    file::from_toml_str(&text, "x8-pwm.toml").unwrap()
}

#[test]
fn the_ulog_holds_the_csv_flight_at_1000_250_and_100_hz_with_jittered_steps() {
    let x8 = presets::by_name("x8-octorotor").unwrap();
    let pwm = x8_pwm();
    let n = x8.rotor_count();
    for (rate, step, attitude, velocity, motors) in
        [(1000.0, 0.0005, 250.0, 50.0, 500.0), (250.0, 0.001, 100.0, 50.0, 250.0), (100.0, 0.001, 100.0, 10.0, 100.0)]
    {
        let ulog = format!(
            "rate = {rate:?}\nattitude_rate = {attitude:?}\nvelocity_rate = {velocity:?}\nmotor_rate = {motors:?}\njitter = 0.3\n"
        );
        let out = simulate(&format!("rates{rate}"), step, 2.0, &ulog, Some(1.0));
        let log = out.join("flight_log.ulg");
        let (header, rows) = csv(&out);
        let col = |name: &str| header.iter().position(|h| h == name).unwrap();
        let flight = read_px4_log(log.to_str().unwrap(), &x8).unwrap();
        let by_pwm = read_px4_log(log.to_str().unwrap(), &pwm).unwrap();
        assert_eq!(by_pwm.motor_topic, Some("actuator_outputs"));
        let gyro = times(&log, "vehicle_angular_velocity");
        let (att, vel, mot) =
            (times(&log, "vehicle_attitude"), times(&log, "vehicle_local_position"), times(&log, "actuator_motors"));
        // One row per gyro sample, none left out (every topic is written at the first row).
        assert_eq!(flight.rows_before_all_topics, 0);
        assert_eq!(flight.rows.len(), gyro.len(), "{rate} Hz");
        // The rates asked for, on average, in uneven whole simulation steps.
        let step_us = (step * 1e6).round() as u64;
        for (topic, t, r) in [("gyro", &gyro, rate), ("attitude", &att, attitude), ("velocity", &vel, velocity)] {
            let steps: Vec<u64> = t.windows(2).map(|w| w[1] - w[0]).collect();
            let mean = steps.iter().sum::<u64>() as f64 / steps.len() as f64 * 1e-6;
            // The due times are a random walk of mean step 1/r: the mean of N steps is off
            // by ε/√(3N) (one σ) relative, plus one simulation step at the end.
            let n = steps.len() as f64;
            let bound = 3.0 * 0.3 / (3.0 * n).sqrt() + step * r / n;
            assert!((mean * r - 1.0).abs() < bound, "{topic} at {r} Hz: mean step {mean} s, bound {bound}");
            assert!(steps.iter().all(|s| s % step_us == 0), "{topic}: whole simulation steps");
            assert!(steps.iter().max() > steps.iter().min(), "{topic}: jittered steps");
        }
        for (k, row) in flight.rows.iter().enumerate() {
            let t = gyro[k];
            assert!((row.t - t as f64 * 1e-6).abs() < 1e-9, "row {k}: t = {}", row.t);
            let at_row = &rows[&t];
            for a in 0..3 {
                close(row.omega[a], at_row[col(["wx", "wy", "wz"][a])], "rate");
                close(row.specific_force.unwrap()[a], at_row[col(["ax", "ay", "az"][a])], "specific force");
            }
            let at_att = &rows[&latest(&att, t)];
            for i in 0..3 {
                for j in 0..3 {
                    close(row.rotation[(i, j)], at_att[col(&format!("r{}{}", i + 1, j + 1))], "attitude");
                }
            }
            let at_vel = &rows[&latest(&vel, t)];
            for a in 0..3 {
                close(row.velocity[a], at_vel[col(["vx", "vy", "vz"][a])], "velocity");
            }
            let at_mot = &rows[&latest(&mot, t)];
            for i in 0..n {
                let cmd = at_mot[col(&format!("cmd{}", i + 1))];
                close(flight.speeds[k * n + i], cmd, "speed (actuator_motors)");
                assert!((by_pwm.speeds[k * n + i] - cmd).abs() < 0.05, "speed (actuator_outputs)");
            }
        }
        let _ = std::fs::remove_dir_all(out.parent().unwrap());
    }
}

/// EST rows of `identify` on `log`: (t, fault_rotor); and its stdout.
fn identify(airframe: &str, log: &Path, est: &Path) -> (Vec<(f64, usize)>, String) {
    let o = bin().arg("identify").arg(airframe).arg(log).arg("--out").arg(est).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(est).unwrap();
    let rows = text
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[5].parse().unwrap())
        })
        .collect();
    (rows, String::from_utf8_lossy(&o.stdout).into_owned())
}

const KHZ: &str = "rate = 1000.0\nattitude_rate = 250.0\nvelocity_rate = 50.0\nmotor_rate = 500.0\njitter = 0.3\n";

#[test]
fn identify_on_a_1khz_ulog_names_the_rotor_within_0_1_s_and_nothing_without_a_fault() {
    let out = simulate("khz-fault", 0.0005, 4.0, KHZ, Some(3.0));
    let (rows, stdout) = identify("x8-octorotor", &out.join("flight_log.ulg"), &out.join("est.csv"));
    assert!(stdout.contains("ulog: rows on `vehicle_angular_velocity`"), "{stdout}");
    let first = rows.iter().find(|r| r.1 != 0).expect("a fault is declared");
    assert_eq!(first.1, 1, "rotor 1 is the faulty one");
    assert!(first.0 > 3.0 && first.0 <= 3.1, "declared at {} s", first.0);
    let _ = std::fs::remove_dir_all(out.parent().unwrap());
    let out = simulate("khz-healthy", 0.0005, 4.0, KHZ, None);
    let (rows, stdout) = identify("x8-octorotor", &out.join("flight_log.ulg"), &out.join("est.csv"));
    assert!(rows.iter().all(|r| r.1 == 0), "a fault was declared on a healthy flight: {stdout}");
    assert!(stdout.contains("fault: none declared"), "{stdout}");
    let _ = std::fs::remove_dir_all(out.parent().unwrap());
}

/// The rates real logs have: PX4 logs `vehicle_angular_velocity` at 100–250 Hz with uneven
/// steps. The same flights as at 1 kHz, logged at 250 Hz (2.8–4.5 ms steps) and 100 Hz
/// (7–13 ms).
#[test]
fn identify_on_250_and_100_hz_ulogs_names_the_rotor_within_0_1_s_and_nothing_without_a_fault() {
    for rate in [250.0, 100.0] {
        let ulog = format!(
            "rate = {rate:?}\nattitude_rate = {rate:?}\nvelocity_rate = 50.0\nmotor_rate = {rate:?}\njitter = 0.3\n"
        );
        let out = simulate(&format!("hz{rate}-fault"), 0.0005, 4.0, &ulog, Some(3.0));
        let (rows, stdout) = identify("x8-octorotor", &out.join("flight_log.ulg"), &out.join("est.csv"));
        let first = rows.iter().find(|r| r.1 != 0).unwrap_or_else(|| panic!("{rate} Hz: nothing declared: {stdout}"));
        assert_eq!(first.1, 1, "{rate} Hz: rotor 1 is the faulty one: {stdout}");
        assert!(first.0 > 3.0 && first.0 <= 3.1, "{rate} Hz: declared at {} s", first.0);
        assert!(rows.iter().all(|r| r.1 == 0 || r.1 == 1), "{rate} Hz: a healthy rotor was declared: {stdout}");
        let _ = std::fs::remove_dir_all(out.parent().unwrap());
        let out = simulate(&format!("hz{rate}-healthy"), 0.0005, 4.0, &ulog, None);
        let (rows, stdout) = identify("x8-octorotor", &out.join("flight_log.ulg"), &out.join("est.csv"));
        assert!(rows.iter().all(|r| r.1 == 0), "{rate} Hz: a fault was declared on a healthy flight: {stdout}");
        assert!(stdout.contains("fault: none declared"), "{rate} Hz: {stdout}");
        let _ = std::fs::remove_dir_all(out.parent().unwrap());
    }
}

#[test]
fn a_cut_ulog_is_read_to_its_last_message_and_a_stranger_is_refused() {
    let out = simulate("cut", 0.001, 1.5, "rate = 250.0\n", None);
    let bytes = std::fs::read(out.join("flight_log.ulg")).unwrap();
    let cut = out.join("cut.ulg");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3 + 7]).unwrap();
    let o = bin().arg("identify").arg("x8-octorotor").arg(&cut).arg("--out").arg(out.join("e.csv")).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("the file ends inside a message at byte")
            && stderr.contains("read up to the last complete message, t = "),
        "{stderr}"
    );
    // Not a ULog: exit 2, named so (a CSV under a .ulg name).
    let stranger = out.join("stranger.ulg");
    std::fs::copy(out.join("flight_log.csv"), &stranger).unwrap();
    let o =
        bin().arg("identify").arg("x8-octorotor").arg(&stranger).arg("--out").arg(out.join("f.csv")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("stranger.ulg: not a ULog file"), "{o:?}");
    // import-px4 writes the airframe from the log's CA_ROTOR* parameters: the X8's geometry.
    let o = bin().arg("import-px4").arg(out.join("flight_log.ulg")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let imported = file::from_toml_str(&String::from_utf8_lossy(&o.stdout), "imported.toml").unwrap();
    let x8 = presets::by_name("x8-octorotor").unwrap();
    assert_eq!(imported.rotor_count(), x8.rotor_count());
    for (a, b) in imported.rotors().iter().zip(x8.rotors()) {
        assert!((a.position - b.position).norm() < 1e-6 && (a.axis - b.axis).norm() < 1e-6);
        assert_eq!(a.spin, b.spin);
        assert!(
            (a.torque_coefficient / a.thrust_coefficient - b.torque_coefficient / b.thrust_coefficient).abs() < 1e-6
        );
        assert!((a.thrust_coefficient / b.thrust_coefficient - 1.0).abs() < 1e-6);
    }
    let _ = std::fs::remove_dir_all(out.parent().unwrap());
}
