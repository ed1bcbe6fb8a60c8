//! The messages of a configuration's violations as they are reported: a number too long to
//! read (`1e300` is 301 digits in full) in exponent form, and one message for a value that is not
//! finite (the bounds it is compared with would say nothing more).

/// Numbers longer than this in a message are written in exponent form (`u64::MAX` has 20
/// digits and stays whole).
const LONGEST_NUMBER: usize = 21;

/// The reported form of `errors` (never empty when `errors` is not).
pub(crate) fn tidy(errors: Vec<String>) -> Vec<String> {
    let errors: Vec<String> = errors.iter().map(|e| compact_numbers(e)).collect();
    let not_finite: Vec<&str> = errors
        .iter()
        .filter(|e| e.contains("must be finite"))
        .filter_map(|e| non_finite_keys(e).into_iter().next())
        .collect();
    errors
        .iter()
        .filter(|e| {
            let keys = non_finite_keys(e);
            e.contains("must be finite")
                || !(keys.is_empty() || keys.iter().all(|k| not_finite.contains(k)))
                || keys.is_empty() && !not_finite.iter().any(|k| names_in_bound(e, k))
        })
        .cloned()
        .collect()
}

/// Whether `msg` (`section.key = value: must be ...`) compares with the key `other` of its own
/// section by its short name (gnc-core's messages: `must be > taper_altitude_m`).
fn names_in_bound(msg: &str, other: &str) -> bool {
    let Some((section, name)) = other.rsplit_once('.') else {
        return false;
    };
    let Some((subject, bound)) = msg.split_once(": ") else {
        return false;
    };
    subject.starts_with(&format!("{section}."))
        && bound.match_indices(name).any(|(at, _)| {
            let before = bound[..at].chars().next_back();
            let after = bound[at + name.len()..].chars().next();
            let word = |c: Option<char>| c.is_none_or(|c| !(c.is_alphanumeric() || c == '_' || c == '.'));
            word(before) && word(after)
        })
}

/// The keys a message gives a non-finite value (`key = inf`, `key = -inf`, `key = NaN`).
fn non_finite_keys(msg: &str) -> Vec<&str> {
    let mut keys = Vec::new();
    for value in [" = inf", " = -inf", " = NaN"] {
        for (at, _) in msg.match_indices(value) {
            let end = msg[at + value.len()..].chars().next();
            if end.is_some_and(|c| c.is_alphanumeric()) {
                continue;
            }
            let start = msg[..at]
                .rfind(|c: char| !(c.is_alphanumeric() || c == '_' || c == '.'))
                .map_or(0, |i| i + 1);
            keys.push(&msg[start..at]);
        }
    }
    keys
}

/// `msg` with every number longer than [`LONGEST_NUMBER`] characters in exponent form.
fn compact_numbers(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        let len =
            rest[start..].find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(rest.len() - start);
        let token = &rest[start..start + len];
        out.push_str(&rest[..start]);
        match token.parse::<f64>() {
            Ok(x) if token.len() > LONGEST_NUMBER => out.push_str(&format!("{x:e}")),
            _ => out.push_str(token),
        }
        rest = &rest[start + len..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_are_written_in_exponent_form() {
        let msg = format!("a.b = {}: must be <= {} (and {})", 1e300, 1e-300, u64::MAX);
        assert_eq!(compact_numbers(&msg), format!("a.b = 1e300: must be <= 1e-300 (and {})", u64::MAX));
        assert_eq!(compact_numbers("x = -2.5: 12 runs"), "x = -2.5: 12 runs");
    }

    #[test]
    fn a_value_that_is_not_finite_has_one_message() {
        let errors = vec![
            "vehicle.dry_mass = inf: must be finite".to_string(),
            "vehicle.dry_mass = inf: must be < vehicle.mass = 1283".to_string(),
            "orbit.aposelenium_altitude = 100000: must be >= orbit.periselenium_altitude = inf".to_string(),
            "envelope.v_r_min = -1: must be <= envelope.v_r_max = NaN".to_string(),
        ];
        // The periselenium altitude's own message is not among them: the comparison stays.
        assert_eq!(tidy(errors.clone()), [&errors[0], &errors[2], &errors[3]].map(String::clone));
        // gnc-core names the other key of its section without its value.
        let hold = vec![
            "target.hold.taper_altitude_m = inf: must be finite".to_string(),
            "target.hold.hover_altitude_m = 40: must be 0 (off) or > taper_altitude_m".to_string(),
            "target.hold.hover_release_m = 2: must be <= capture_radius_m".to_string(),
        ];
        assert_eq!(tidy(hold.clone()), [&hold[0], &hold[2]].map(String::clone));
        let only = vec!["a.b = inf: must be < c".to_string()];
        assert_eq!(tidy(only.clone()), only);
    }
}
