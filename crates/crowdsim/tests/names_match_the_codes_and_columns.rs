//! The name tables the binding exports (event codes, metric columns, option values)
//! say what the codes and columns really hold.

use crowdsim::{EpisodeMetrics, Outcome, EVENT_NAMES, EVENT_RESET, OPTION_VALUES, OPTION_VALUE_NAMES};

#[test]
fn event_names_follow_the_codes() {
    assert_eq!(EVENT_NAMES, ["none", "success", "collision", "timeout", "reset"]);
    for outcome in Outcome::ALL {
        let expected = if outcome.is_done() { outcome.name() } else { "none" };
        assert_eq!(EVENT_NAMES[outcome as usize], expected);
    }
    assert_eq!(EVENT_NAMES[EVENT_RESET as usize], "reset");
}

#[test]
fn metric_names_are_the_fields_in_write_order() {
    let m = EpisodeMetrics {
        outcome: Outcome::Collision,
        steps: 11,
        time: 2.75,
        energy: 3.5,
        path_length: 4.25,
        min_distance: -0.125,
        discomfort_steps: 7,
    };
    let mut row = [0.0; EpisodeMetrics::LEN];
    m.write(&mut row);
    let fields = serde_json::to_value(m).unwrap();
    for (name, value) in EpisodeMetrics::NAMES.iter().zip(row) {
        let field = &fields[name];
        assert!(!field.is_null(), "{name} is not a field");
        let expected = if *name == "outcome" { f64::from(m.outcome as u8) } else { field.as_f64().unwrap() };
        assert_eq!(value, expected, "column {name}");
    }
    let object = fields.as_object().unwrap();
    assert_eq!(object.len(), EpisodeMetrics::LEN);
}

#[test]
fn option_value_names_are_the_four_option_values() {
    assert_eq!(OPTION_VALUE_NAMES.len(), OPTION_VALUES);
    assert_eq!(OPTION_VALUE_NAMES, ["unit_goal", "extra_path", "close_dist", "reward"]);
}
