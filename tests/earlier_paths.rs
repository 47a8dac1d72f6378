//! The simulator's earlier flat paths (`simulation::plant`, `simulation::controller`,
//! `simulation::world::Belief`, …) still name the same items for one release, as
//! deprecated re-exports of the parts they moved to (`world/`, `flight/`, `output/`,
//! `scenario/`).
#![allow(deprecated)]

use std::any::TypeId;

use rotor_ftc::simulation;

#[test]
fn the_earlier_flat_paths_name_the_moved_items() {
    let same = [
        (TypeId::of::<simulation::plant::State>(), TypeId::of::<simulation::world::plant::State>()),
        (TypeId::of::<simulation::motors::Motors>(), TypeId::of::<simulation::world::motors::Motors>()),
        (TypeId::of::<simulation::battery::BatterySag>(), TypeId::of::<simulation::world::battery::BatterySag>()),
        (TypeId::of::<simulation::wind::Wind>(), TypeId::of::<simulation::world::wind::Wind>()),
        (TypeId::of::<simulation::sensors::Sensors>(), TypeId::of::<simulation::world::sensors::Sensors>()),
        (TypeId::of::<simulation::sensors::Measurement>(), TypeId::of::<simulation::signals::Measurement>()),
        (TypeId::of::<simulation::sensors::Delays>(), TypeId::of::<simulation::signals::Delays>()),
        (
            TypeId::of::<simulation::controller::Controller>(),
            TypeId::of::<simulation::flight::controller::Controller>(),
        ),
        (
            TypeId::of::<simulation::trajectory::Trajectory>(),
            TypeId::of::<simulation::flight::trajectory::Trajectory>(),
        ),
        (TypeId::of::<simulation::world::Belief>(), TypeId::of::<simulation::flight::Belief>()),
        (TypeId::of::<simulation::world::Timing>(), TypeId::of::<simulation::flight::Timing>()),
        (TypeId::of::<simulation::world::ToldSensors>(), TypeId::of::<simulation::flight::ToldSensors>()),
        (TypeId::of::<simulation::world::WorldPreset>(), TypeId::of::<simulation::scenario::WorldPreset>()),
        (TypeId::of::<simulation::world::Truth>(), TypeId::of::<simulation::world::truth::Truth>()),
        (TypeId::of::<simulation::record::Record>(), TypeId::of::<simulation::output::record::Record>()),
    ];
    for (i, (old, new)) in same.iter().enumerate() {
        assert_eq!(old, new, "pair {i}");
    }
    // Functions too: the earlier path is the same function.
    let old: fn(&simulation::trajectory::ReferencePoint) -> _ = simulation::controller::feedforward_rates;
    let new: fn(&simulation::trajectory::ReferencePoint) -> _ =
        simulation::flight::reference_attitude::feedforward_rates;
    let at_rest = simulation::trajectory::ReferencePoint::at_rest(nalgebra::Vector3::zeros(), 0.0);
    assert_eq!(old(&at_rest), new(&at_rest));
}
