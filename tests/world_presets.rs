//! `world = "paper" | "realistic"`: the defaults of `[mismatch]`, `[sensors]`, `[wind]`
//! and `[aero]`; every key still set by the file or `--set`; and the wind acting on the
//! plant through the aerodynamics, logged as `wind_x, wind_y, wind_z`.

use rotor_ftc::simulation::output::record::{self, RecordOptions, RunLabels};
use rotor_ftc::simulation::runner::NoFaultTolerance;
use rotor_ftc::simulation::scenario::{Mismatch, Scenario};
use rotor_ftc::simulation::world::sensors::InertialErrors;
use rotor_ftc::simulation::world::wind::WindSettings;

fn with(sets: &[(&str, &str)]) -> Scenario {
    let o: Vec<(String, String)> = sets.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    Scenario::load_with_overrides("paper-case1", &o).unwrap()
}

#[test]
fn the_paper_world_is_the_default_and_the_realistic_one_is_as_hard_as_asked() {
    let p = Scenario::load("paper-case1").unwrap();
    assert_eq!(p.mismatch, Mismatch::uniform(0.8));
    assert_eq!(p.wind, WindSettings::CALM);
    assert_eq!(p.aero, None);
    assert_eq!(p.sensors, InertialErrors::PAPER);
    assert_eq!(with(&[("world", "paper")]).mismatch, p.mismatch);
    // The built-in file leaves the mismatch to the world: `--set world=realistic` alone
    // gives the realistic world's, not the paper's uniform 0.8 on top of it.
    let alone = with(&[("world", "realistic")]);
    assert_eq!(alone.mismatch, rotor_ftc::simulation::scenario::WorldPreset::Realistic.mismatch());
    let r = with(&[("world", "realistic"), ("mismatch.factor", "1.0"), ("mismatch.inertia", "0.85")]);
    assert_eq!(r.mismatch, alone.mismatch, "the two --set the docs used to need change nothing now");
    let m = r.mismatch;
    assert_eq!((m.mass, m.inertia, m.thrust_coefficient), (1.0, 0.85, 1.0));
    assert_eq!((m.rotor_spread, m.com_offset), (0.02, 0.003));
    assert_eq!((m.motor_bandwidth, m.gyro_delay, m.gyro_noise), (1.15, 0.002, 0.5));
    assert_eq!((r.wind.mean, r.wind.turbulence), (3.0, 1.0));
    assert!(r.aero.is_some());
    assert_eq!((r.sensors.gyro_bias, r.sensors.vibration), (0.01, 0.002));
    // Any key still wins over the preset, and sweeps' values pass the same way.
    for v in ["0", "0.5", "2"] {
        assert_eq!(with(&[("world", "realistic"), ("wind.turbulence", v)]).wind.turbulence, v.parse::<f64>().unwrap());
    }
    assert_eq!(with(&[("world", "realistic"), ("aero.enabled", "false")]).aero, None);
    // The allocation sheds yaw first in the realistic world only; the key wins both ways.
    assert!(!p.gains.yaw_last, "the paper's clip");
    assert!(r.gains.yaw_last);
    assert!(!with(&[("world", "realistic"), ("gains.yaw_last", "false")]).gains.yaw_last);
    assert!(with(&[("gains.yaw_last", "true")]).gains.yaw_last);
    let e = Scenario::load_with_overrides("paper-case1", &[("world".into(), "mars".into())]).unwrap_err();
    assert!(e.to_string().contains("`world`: expected one of paper, realistic"), "{e}");
    let e = Scenario::load_with_overrides("paper-case1", &[("aero.flapping".into(), "1e-5".into())]).unwrap_err();
    assert!(e.to_string().contains("only with `enabled = true`"), "{e}");
    let e = Scenario::load_with_overrides("paper-case1", &[("wind.turbulence".into(), "-1".into())]).unwrap_err();
    assert!(e.to_string().contains("`wind.turbulence`"), "{e}");
}

/// Hover for 15 s in a steady 3 m/s wind towards the east (+y) with the aerodynamics on:
/// the rotor drag pushes the vehicle downwind, so it settles east of its hover point; in
/// still air with the same aerodynamics it stays put.
#[test]
fn a_steady_wind_pushes_the_vehicle_downwind_through_the_aerodynamics() {
    let end_offset = |mean: &str| {
        let s = with(&[
            ("trajectory", "{ kind = \"hover\", position = [0.0, 0.0, -5.0] }"),
            ("fault", "[]"),
            ("duration", "15.0"),
            ("aero.enabled", "true"),
            ("wind.mean", mean),
            ("wind.direction_deg", "90"),
            ("noise.position", "0"),
            ("noise.velocity", "0"),
        ]);
        let mut sim = s.build(NoFaultTolerance).unwrap();
        let options = RecordOptions { duration: s.duration, output_rate: 10.0, flight_log: true, alpha_window: 1.0 };
        let labels = RunLabels { scenario: "wind", ftc: false, seed: 1 };
        let rec = record::run(&mut sim, &options, &labels, &mut |_| {}).unwrap();
        let wind_y = rec.timeseries_column("wind_y").unwrap();
        assert!(wind_y.iter().all(|w| (w - mean.parse::<f64>().unwrap()).abs() < 1e-12));
        assert!(rec.flight_log_columns.ends_with(&["ax".to_string(), "ay".into(), "az".into()]));
        sim.state().position
    };
    let calm = end_offset("0");
    let windy = end_offset("3");
    assert!(calm.xy().norm() < 0.02, "calm: {calm}");
    assert!(windy.y > 0.1, "downwind (east) offset expected: {windy}");
}

/// The coefficients belong to the airframe: a scenario flying an airframe file whose
/// `[aero]` table gives `rotor_drag` and `flapping` gets those (the other keys from the
/// size law, here the paper hexarotor's own numbers) once `[aero] enabled`; a key of the
/// scenario's `[aero]` wins over the airframe's; off, there are none.
#[test]
fn the_aero_coefficients_come_from_the_airframe_file_and_a_scenario_key_wins() {
    use rotor_ftc::airframe::{AeroCoefficients, Airframe};
    use rotor_ftc::simulation::scenario::BUILT_IN;
    let dir = std::env::temp_dir().join(format!("rotor-ftc-world-aero-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shipped = concat!(env!("CARGO_MANIFEST_DIR"), "/airframes/paper-hexarotor.toml");
    let hexa = std::fs::read_to_string(shipped).unwrap();
    let at = hexa.find("\n[[rotor]]").unwrap() + 1;
    let with_aero = format!("{}[aero]\nrotor_drag = 3e-3\nflapping = 2e-5\n\n{}", &hexa[..at], &hexa[at..]);
    std::fs::write(dir.join("hexa-aero.toml"), with_aero).unwrap();
    let airframe = Airframe::load(dir.join("hexa-aero.toml").to_str().unwrap()).unwrap();
    // The size law gives the paper hexarotor RotorPy's scaled coefficients (to rounding).
    let p = Airframe::load("paper-hexarotor").unwrap().aero();
    let r = AeroCoefficients::PAPER_HEXAROTOR;
    for ((key, a), (_, b)) in p.entries().into_iter().zip(r.entries()) {
        assert!((a - b).abs() <= 1e-12 * b.abs(), "{key}: {a} vs {b}");
    }
    // (The file's rotor positions are the preset's to the last bit or two: its own defaults.)
    let mut expected = Airframe::load(shipped).unwrap().aero();
    (expected.rotor_drag, expected.flapping) = (3e-3, 2e-5);
    assert_eq!(airframe.aero(), expected);

    let case1 = BUILT_IN.iter().find(|(n, _)| *n == "paper-case1").unwrap().1;
    let text = case1.replace("airframe = \"paper-hexarotor\"", "airframe = \"hexa-aero.toml\"");
    assert_ne!(text, case1);
    let load = |extra: &str| Scenario::from_toml_str(&format!("{text}\n{extra}"), "t.toml", "t", &dir).unwrap();
    assert_eq!(load("").aero, None);
    assert_eq!(load("[aero]\nenabled = true\n").aero, Some(expected));
    assert_eq!(
        load("[aero]\nenabled = true\nrotor_drag = 4e-3\n").aero,
        Some({
            let mut e = expected;
            e.rotor_drag = 4e-3;
            e
        })
    );
    // The preset airframe (no `[aero]` table) flies the paper hexarotor's coefficients.
    assert_eq!(with(&[("aero.enabled", "true")]).aero, Some(p));
    std::fs::remove_dir_all(&dir).ok();
}

/// Battery sag of 8 % over 60 s in a noise-free hover: the true thrust must stay `m g`, so
/// the true rotor speeds stay and the flight computer's commands rise as
/// `1 / v(t) = 1 / √(1 − 0.08 t/60 …)` (`proofs/world_battery_sag.md`): +4.26 % at 60 s
/// (`1/√0.92`), +2.08 % at 30 s (`1/(1 − (1 − √0.92)/2)`). Without sag nothing moves.
/// The preset turns it on at 8 % over 20 min; `--set` reaches both keys.
#[test]
fn with_battery_sag_the_hover_commands_rise_as_the_voltage_falls() {
    use rotor_ftc::simulation::world::battery::BatterySag;
    assert_eq!(Scenario::load("paper-case1").unwrap().battery.sag, 0.0);
    assert_eq!(with(&[("world", "realistic")]).battery, BatterySag { sag: 0.08, over: 1200.0 });
    assert_eq!(with(&[("world", "realistic"), ("battery.sag", "0.04")]).battery.sag, 0.04);
    let e = Scenario::load_with_overrides("paper-case1", &[("battery.sag".into(), "0.95".into())]).unwrap_err();
    assert!(e.to_string().contains("`battery.sag`"), "{e}");
    let e = Scenario::load_with_overrides("paper-case1", &[("battery.over".into(), "0".into())]).unwrap_err();
    assert!(e.to_string().contains("`battery.over`"), "{e}");

    // The root mean square of the commanded and of the true speeds at 0, 30 and 60 s.
    let speeds = |sag: &str| {
        let s = with(&[
            ("trajectory", "{ kind = \"hover\", position = [0.0, 0.0, -5.0] }"),
            ("fault", "[]"),
            ("duration", "60.0"),
            ("battery.sag", sag),
            ("battery.over", "60"),
            ("noise.angular_velocity", "0"),
            ("noise.attitude", "0"),
            ("noise.position", "0"),
            ("noise.velocity", "0"),
        ]);
        let rms = |w: &[f64]| (w.iter().map(|x| x * x).sum::<f64>() / w.len() as f64).sqrt();
        let mut sim = s.build(NoFaultTolerance).unwrap();
        let mut out = Vec::new();
        for k in 0..=60_000u32 {
            if k % 30_000 == 0 {
                out.push((rms(sim.controller().commanded_speed()), rms(sim.motors().speeds())));
            }
            if k < 60_000 {
                sim.step().unwrap();
            }
        }
        out
    };
    let sagging = speeds("0.08");
    let (c0, t0) = sagging[0];
    let rise = [1.0, 1.0 / (1.0 - (1.0 - 0.92f64.sqrt()) / 2.0), 1.0 / 0.92f64.sqrt()];
    for (k, &(c, t)) in sagging.iter().enumerate() {
        assert!((c / c0 - rise[k]).abs() < 2e-4, "{} s: commands × {} (expected × {})", 30 * k, c / c0, rise[k]);
        assert!((t / t0 - 1.0).abs() < 2e-4, "{} s: true speeds × {}", 30 * k, t / t0);
    }
    let steady = speeds("0");
    assert!(steady.iter().all(|&(c, _)| (c / steady[0].0 - 1.0).abs() < 1e-6), "{steady:?}");
}
