//! Serde for distances that may be unreachable: `+inf`/NaN are written as JSON `null` and read
//! back as `+inf`, so records round-trip (JSON has no infinity).

use serde::{Deserialize, Deserializer, Serializer};

/// Writes a finite distance as a number and a non-finite one as `null`.
pub(crate) fn serialize<S: Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    if value.is_finite() {
        serializer.serialize_some(value)
    } else {
        serializer.serialize_none()
    }
}

/// Reads a number, or `null` as `+inf` (unreachable).
pub(crate) fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
    Option::<f64>::deserialize(deserializer).map(|value| value.unwrap_or(f64::INFINITY))
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Probe {
        #[serde(with = "super")]
        d_m: f64,
    }

    #[test]
    fn finite_values_round_trip_and_infinity_becomes_null() {
        let json = serde_json::to_string(&Probe { d_m: 2.5 }).unwrap();
        assert_eq!(json, r#"{"d_m":2.5}"#);
        assert_eq!(serde_json::from_str::<Probe>(&json).unwrap().d_m, 2.5);

        let json = serde_json::to_string(&Probe { d_m: f64::INFINITY }).unwrap();
        assert_eq!(json, r#"{"d_m":null}"#);
        assert_eq!(
            serde_json::from_str::<Probe>(&json).unwrap().d_m,
            f64::INFINITY
        );
        let json = serde_json::to_string(&Probe { d_m: f64::NAN }).unwrap();
        assert_eq!(json, r#"{"d_m":null}"#);
    }
}
