//! Does it stay up? The settling after the first pad contact (docs/model.md §14,
//! docs/terrain.md): the energy method against the table of docs/model.md, the contact simulation's
//! critical speeds, the cases where the energy method is not enough, step halving and the input
//! checks. `cargo test -p lander-sim --test settling -- --nocapture` prints the measured tables.

use lander_sim::Config;
use lander_sim::model::settling::{
    self, ContactModel, FirstContact, Geometry, critical_contact_speed, critical_speed, settle, tip_margin,
};

/// g = mu / R^2 of the default Moon, m/s^2.
fn gravity() -> f64 {
    settling::surface_gravity(&Config::default())
}

/// The paper's vehicle: J/m = 447 / 700 m^2 (819 / 1283 at the start), a = 1.0 m, h = 0.95 m.
const PAPER: Geometry = Geometry { pad_offset: 1.0, cm_height: 0.95, inertia_per_mass: 447.0 / 700.0 };
/// The paper's vehicle seen along a diagonal of its pads: a = 0.707 m.
const DIAGONAL: Geometry = Geometry { pad_offset: 0.707, ..PAPER };
/// A Nova-C class lander: a cylinder 4.0 x 1.6 m, a = 1.6 m, h = 2.0 m, J/m = 1.49 m^2.
const NOVA_C: Geometry = Geometry { pad_offset: 1.6, cm_height: 2.0, inertia_per_mass: 1.49 };

const SLOPES: [f64; 6] = [0.0, 5.0, 10.0, 15.0, 20.0, 30.0];

/// A row of the critical speeds of docs/model.md §14, m/s, downhill, w = 0, body aligned with
/// the terrain, at `SLOPES`.
struct Row {
    name: &'static str,
    geom: Geometry,
    /// Static tip angle, deg.
    tip_deg: f64,
    /// The energy method.
    energy: [f64; 6],
    /// The contact simulation.
    contact: [f64; 6],
}

const TABLE: [Row; 3] = [
    Row {
        name: "paper",
        geom: PAPER,
        tip_deg: 46.5,
        energy: [1.98, 1.78, 1.57, 1.36, 1.15, 0.72],
        contact: [2.00, 1.80, 1.59, 1.38, 1.17, 0.73],
    },
    Row {
        name: "diagonal",
        geom: DIAGONAL,
        tip_deg: 36.7,
        energy: [1.31, 1.14, 0.96, 0.78, 0.60, 0.24],
        contact: [1.34, 1.16, 0.98, 0.80, 0.62, 0.25],
    },
    Row {
        name: "Nova-C",
        geom: NOVA_C,
        tip_deg: 38.7,
        energy: [1.92, 1.68, 1.43, 1.19, 0.94, 0.44],
        contact: [1.94, 1.70, 1.45, 1.20, 0.95, 0.45],
    },
];

/// A catching touchdown aligned with a slope, w = 0.
fn aligned(slope_deg: f64, v_tangential: f64) -> FirstContact {
    FirstContact {
        slope_deg,
        v_tangential,
        v_normal: 0.0,
        tilt_deg: slope_deg,
        rate_deg_s: 0.0,
        pad_catches: true,
    }
}

/// An upright (tilt 0 from the local vertical) catching touchdown.
fn upright(slope_deg: f64, v_tangential: f64, v_normal: f64) -> FirstContact {
    FirstContact { v_normal, tilt_deg: 0.0, ..aligned(slope_deg, v_tangential) }
}

/// The contact simulation's critical speed, m/s, between 0 and 6 m/s in 16 halvings (0.1 mm/s).
fn contact_critical(geom: &Geometry, contact: &FirstContact, model: &ContactModel) -> f64 {
    critical_contact_speed(geom, gravity(), contact, model, 6.0, 16).unwrap().expect("tips at 6 m/s")
}

fn rel(x: f64, reference: f64) -> f64 {
    (x / reference - 1.0).abs()
}

#[test]
fn the_energy_method_gives_the_table_to_one_percent() {
    let g = gravity();
    assert!(rel(g, 1.6242) < 1e-4, "g = {g}");
    for Row { name, geom, tip_deg, energy, .. } in TABLE {
        let tip = geom.static_tip_angle().to_degrees();
        assert!((tip - tip_deg).abs() < 0.05, "{name}: static tip angle {tip} deg, table {tip_deg}");
        for (slope, want) in SLOPES.iter().zip(energy) {
            let u = critical_speed(&geom, g, slope.to_radians(), 0.0, true);
            println!("energy {name:9} {slope:4.0} deg: {u:.4} m/s (table {want})");
            assert!(rel(u, want) < 0.01, "{name} at {slope} deg: {u} m/s, table {want}");
            // The margin is 1 at the critical speed, below it under, above it over.
            let m = tip_margin(&geom, g, slope.to_radians(), u, 0.0);
            assert!((m - 1.0).abs() < 1e-9, "{name} at {slope} deg: margin {m} at the critical speed");
            assert!(tip_margin(&geom, g, slope.to_radians(), 0.9 * u, 0.0) < 1.0);
            assert!(tip_margin(&geom, g, slope.to_radians(), 1.1 * u, 0.0) > 1.0);
        }
    }
}

/// Uphill the barrier is atan(a / h) + theta: more speed to tip; w adds a w / h (3.03 m/s for the
/// paper's vehicle flat with w = 1 m/s); beyond the static tip angle there is no barrier.
#[test]
fn the_energy_method_uphill_with_speed_into_the_terrain_and_beyond_the_tip_angle() {
    let g = gravity();
    let ten = 10f64.to_radians();
    let down = critical_speed(&PAPER, g, ten, 0.0, true);
    let up = critical_speed(&PAPER, g, ten, 0.0, false);
    let flat = critical_speed(&PAPER, g, 0.0, 0.0, true);
    assert!(down < flat && flat < up, "downhill {down}, flat {flat}, uphill {up}");
    assert!(rel(tip_margin(&PAPER, g, ten, -up, 0.0), 1.0) < 1e-9);
    let w1 = critical_speed(&PAPER, g, 0.0, 1.0, true);
    assert!(rel(w1, 3.03) < 0.01, "flat, w = 1 m/s: {w1} m/s");
    assert_eq!(tip_margin(&PAPER, g, 0.0, 1.0, 1.0), 0.0, "the speed into the terrain turns the catch back");
    let steep = 50f64.to_radians();
    assert_eq!(critical_speed(&PAPER, g, steep, 0.0, true), 0.0);
    assert_eq!(tip_margin(&PAPER, g, steep, 0.0, 0.0), f64::INFINITY);
}

/// The contact simulation's critical speed (catching pad, mu = 5; aligned; w = 0) within 5% of
/// the table's contact column for the three vehicles at every slope of the table.
#[test]
fn the_contact_simulation_gives_the_table_critical_speeds_to_five_percent() {
    let model = ContactModel::default();
    for Row { name, geom, contact, .. } in TABLE {
        for (slope, want) in SLOPES.iter().zip(contact) {
            let u = contact_critical(&geom, &aligned(*slope, 1.0), &model);
            println!("contact {name:9} {slope:4.0} deg: {u:.3} m/s (table {want})");
            assert!(rel(u, want) < 0.05, "{name} at {slope} deg: {u} m/s, table {want}");
        }
    }
}

/// With speed into the terrain the energy method is optimistic for the squat paper vehicle: flat,
/// w = 1 m/s, the contact simulation tips from 2.64 m/s (docs/model.md §14), below the energy
/// method's 3.03 m/s: both pads take the vertical impulse, and the uphill pad's share tips about
/// the catching one.
#[test]
fn speed_into_the_terrain_the_energy_method_is_optimistic() {
    let model = ContactModel::default();
    let contact = FirstContact { v_normal: 1.0, ..aligned(0.0, 1.0) };
    let u = contact_critical(&PAPER, &contact, &model);
    let energy = critical_speed(&PAPER, gravity(), 0.0, 1.0, true);
    println!("paper flat, w = 1 m/s: contact {u:.3} m/s, energy {energy:.3} m/s");
    assert!(rel(energy, 3.03) < 0.01, "energy {energy} m/s");
    assert!(rel(u, 2.64) < 0.05, "contact {u} m/s");
    assert!(u < 0.95 * energy, "contact {u} m/s against the energy method's {energy}");
    let dry = contact_critical(&PAPER, &aligned(0.0, 1.0), &model);
    assert!(u > dry, "w = 1 m/s: {u}, w = 0: {dry}");
}

/// Upright (tilt 0 from the local vertical) on a slope the uphill pad touches first and skids;
/// the catch comes at the downhill pad after the fall onto it, and the aligned numbers apply to
/// an upright touchdown too (within 10%). At 30 deg the paper's vehicle tips with no speed at
/// all (the fall onto the downhill pad is enough), as does the diagonal at 20 deg (static tip
/// angle 36.7 deg); the energy method, which sees no speed, gives them a margin of 0.
#[test]
fn an_upright_lander_on_a_slope_falls_onto_its_downhill_pad() {
    let model = ContactModel::default();
    let g = gravity();
    for (name, geom, slope) in [("paper", PAPER, 30.0), ("diagonal", DIAGONAL, 20.0)] {
        let o = settle(&geom, g, &upright(slope, 0.0, 0.0), &model).unwrap();
        assert!(o.tipped, "{name} upright at {slope} deg at rest: {o:?}");
        assert!(o.resting_tilt_deg > geom.static_tip_angle().to_degrees(), "{o:?}");
        assert_eq!(o.tip_margin, 0.0, "{o:?}");
    }
    for slope in [0.0, 10.0, 20.0] {
        let up = contact_critical(&PAPER, &upright(slope, 1.0, 0.0), &model);
        let al = contact_critical(&PAPER, &aligned(slope, 1.0), &model);
        println!("paper upright {slope:4.0} deg: {up:.3} m/s (aligned {al:.3})");
        assert!(rel(up, al) < 0.1, "upright {up}, aligned {al} at {slope} deg");
        let rest = settle(&PAPER, g, &upright(slope, 0.0, 0.0), &model).unwrap();
        assert!(!rest.tipped, "{rest:?}");
        assert!((rest.resting_tilt_deg - slope).abs() < 0.1, "at {slope} deg: {rest:?}");
    }
}

/// On rigid smooth ground (mu = 0.6 at both pads, below the jam threshold (J/m + a^2) / (a h) =
/// 1.73) no pad catches: the paper's vehicle slides at 3 m/s and stays up, level.
#[test]
fn a_pad_that_does_not_catch_slides_and_stays_up() {
    let model = ContactModel::default();
    let jam = (PAPER.inertia_per_mass + 1.0) / 0.95;
    assert!(model.slip_friction < jam && model.catch_friction > jam);
    for v_normal in [0.0, 1.0] {
        let contact = FirstContact { pad_catches: false, v_normal, ..aligned(0.0, 3.0) };
        let o = settle(&PAPER, gravity(), &contact, &model).unwrap();
        assert!(!o.tipped, "{o:?}");
        assert!(o.resting_tilt_deg.abs() < 0.1, "{o:?}");
        if v_normal == 0.0 {
            assert!(o.tip_margin > 1.0, "the energy method, were the pad to catch: {o:?}");
        }
    }
}

/// Odysseus-like: the Nova-C class lander upright on a 12 deg slope, 2.7 to 3 m/s down, its foot
/// caught, tips for any downhill speed along the terrain from 0.5 m/s; the energy method of an
/// aligned catch calls that safe (margin < 1).
#[test]
fn an_odysseus_like_touchdown_tips_from_half_a_metre_per_second() {
    let model = ContactModel::default();
    for w in [2.7, 2.85, 3.0] {
        for u in [0.5, 1.0, 1.5, 2.0, 3.0] {
            let o = settle(&NOVA_C, gravity(), &upright(12.0, u, w), &model).unwrap();
            assert!(o.tipped, "w {w} m/s, u {u} m/s: {o:?}");
            if u <= 1.0 {
                assert!(o.tip_margin < 1.0, "w {w} m/s, u {u} m/s: {o:?}");
            }
        }
    }
}

/// The step (1e-4 s) is small enough: halving it moves no critical speed by more than 0.5% and
/// changes no outcome above.
#[test]
fn halving_the_step_moves_nothing() {
    let coarse = ContactModel::default();
    let fine = ContactModel { step: coarse.step / 2.0, ..coarse };
    let cases = [
        (PAPER, aligned(0.0, 1.0)),
        (DIAGONAL, aligned(20.0, 1.0)),
        (NOVA_C, aligned(30.0, 1.0)),
        (PAPER, FirstContact { v_normal: 1.0, ..aligned(0.0, 1.0) }),
        (PAPER, upright(10.0, 1.0, 0.0)),
    ];
    for (geom, contact) in cases {
        let (a, b) = (contact_critical(&geom, &contact, &coarse), contact_critical(&geom, &contact, &fine));
        println!("step {} s: {a:.4} m/s, {} s: {b:.4} m/s", coarse.step, fine.step);
        assert!(rel(a, b) < 0.005, "{contact:?}: {a} m/s against {b} m/s");
    }
    let g = gravity();
    for (geom, contact) in [
        (DIAGONAL, upright(20.0, 0.0, 0.0)),
        (NOVA_C, upright(12.0, 0.5, 2.7)),
        (PAPER, upright(20.0, 0.0, 0.0)),
    ] {
        let (a, b) =
            (settle(&geom, g, &contact, &coarse).unwrap(), settle(&geom, g, &contact, &fine).unwrap());
        assert_eq!(a.tipped, b.tipped, "{contact:?}");
    }
}

/// The configuration's vehicle: the default one is the paper's; configs/tall-lander.toml is the
/// Nova-C class.
#[test]
fn touchdown_outcome_reads_the_configuration_vehicle() {
    let cfg = Config::default();
    let geom = Geometry::of(&cfg);
    assert_eq!((geom.pad_offset, geom.cm_height), (1.0, 0.95));
    assert!(rel(geom.inertia_per_mass, PAPER.inertia_per_mass) < 1e-3);
    let tall = Config::from_toml_str(include_str!("../../../configs/tall-lander.toml")).unwrap();
    let t = Geometry::of(&tall);
    assert_eq!((t.pad_offset, t.cm_height), (1.6, 2.0));
    assert!(rel(t.inertia_per_mass, 1.49) < 1e-4, "J/m = {}", t.inertia_per_mass);
    let o = settling::touchdown_outcome(&tall, &upright(12.0, 0.5, 2.85)).unwrap();
    assert!(o.tipped, "{o:?}");
    let slow = settling::touchdown_outcome(&cfg, &aligned(10.0, 1.0)).unwrap();
    assert!(!slow.tipped && (slow.resting_tilt_deg - 10.0).abs() < 0.1, "{slow:?}");
    assert!(slow.tip_margin < 1.0 && slow.tip_margin > 0.0, "{slow:?}");
    let fast = settling::touchdown_outcome(&cfg, &aligned(10.0, 2.0)).unwrap();
    assert!(fast.tipped && fast.tip_margin > 1.0, "{fast:?}");
}

/// Every input out of its bound is an error naming the field and the bound, never a panic.
#[test]
fn bad_inputs_are_errors_naming_the_field() {
    let g = gravity();
    let model = ContactModel::default();
    let ok = aligned(10.0, 1.0);
    let cases: Vec<(FirstContact, &str, &str)> = vec![
        (FirstContact { slope_deg: f64::NAN, ..ok }, "slope_deg", "finite"),
        (FirstContact { slope_deg: 60.0, ..ok }, "slope_deg", "[0, 60)"),
        (FirstContact { slope_deg: -1.0, ..ok }, "slope_deg", "[0, 60)"),
        (FirstContact { v_tangential: f64::INFINITY, ..ok }, "v_tangential", "finite"),
        (FirstContact { v_tangential: 10.5, ..ok }, "v_tangential", "[-10, 10]"),
        (FirstContact { v_normal: -0.1, ..ok }, "v_normal", "[0, 10]"),
        (FirstContact { v_normal: f64::NAN, ..ok }, "v_normal", "finite"),
        (FirstContact { tilt_deg: 60.0, ..ok }, "tilt_deg", "(-60, 60)"),
        (FirstContact { tilt_deg: -55.0, slope_deg: 10.0, ..ok }, "tilt_deg", "terrain normal"),
        (FirstContact { rate_deg_s: 100.0, ..ok }, "rate_deg_s", "[-90, 90]"),
        (FirstContact { rate_deg_s: f64::NEG_INFINITY, ..ok }, "rate_deg_s", "finite"),
    ];
    for (contact, field, bound) in cases {
        let e = settle(&PAPER, g, &contact, &model).unwrap_err().to_string();
        assert!(e.contains(&format!("`{field}`")) && e.contains(bound), "{contact:?}: {e}");
    }
    let flat_pads = Geometry { pad_offset: 0.0, ..PAPER };
    let e = settle(&flat_pads, g, &ok, &model).unwrap_err().to_string();
    assert!(e.contains("vehicle.pad_offset"), "{e}");
    let e = settle(&Geometry { cm_height: f64::NAN, ..PAPER }, g, &ok, &model).unwrap_err().to_string();
    assert!(e.contains("vehicle.cm_height"), "{e}");
    let e = settle(&PAPER, f64::NAN, &ok, &model).unwrap_err().to_string();
    assert!(e.contains("moon.mu"), "{e}");
    let e = settle(&PAPER, g, &ok, &ContactModel { step: 1e-2, ..model }).unwrap_err().to_string();
    assert!(e.contains("`step`"), "{e}");
    let e = settle(&PAPER, g, &ok, &ContactModel { duration: 1e6, ..model }).unwrap_err().to_string();
    assert!(e.contains("`duration`"), "{e}");
    let e = settle(&PAPER, g, &ok, &ContactModel { slip_friction: -1.0, ..model }).unwrap_err().to_string();
    assert!(e.contains("`slip_friction`"), "{e}");
    // Inputs at their bounds run and give finite answers.
    for contact in [
        FirstContact { slope_deg: 59.9, tilt_deg: 59.9, v_tangential: -10.0, v_normal: 10.0, ..ok },
        FirstContact { rate_deg_s: 90.0, tilt_deg: -49.0, ..ok },
        FirstContact { v_tangential: 10.0, v_normal: 10.0, rate_deg_s: -90.0, ..ok },
    ] {
        let o = settle(&PAPER, g, &contact, &model).unwrap();
        assert!(o.resting_tilt_deg.is_finite() && !o.tip_margin.is_nan(), "{contact:?}: {o:?}");
    }
}
