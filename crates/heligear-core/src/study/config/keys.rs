//! Whether a dotted path names a key of the config format. A value set by
//! path (`--set`, Python's `Config.set`) is checked at once, so that a
//! misspelt key is refused where it is written, not when the config is
//! first used.

use super::expand::flatten_sweep;
use super::raw::{from_table, RawConfig, RawDimensionlessConfig};
use crate::error::ConfigError;
use toml::{Table, Value};

/// Refuses `path` when the config format has no such key (the message is
/// the one validation gives: "unknown key (expected ...)"). `table` is the
/// config the value goes into (its form decides which keys exist); the
/// value itself is judged when the config is used.
pub(crate) fn check_key(
    table: &Table,
    source: &str,
    path: &str,
    value: &Value,
) -> Result<(), ConfigError> {
    // `sweep.operating.speed_rpm` sweeps `operating.speed_rpm`; a whole
    // [sweep] table sweeps each of its paths.
    if let Some(swept) = path.strip_prefix("sweep.") {
        return check_key(table, source, swept, first(value))
            .map_err(|e| e.map_key(|_| path.to_string()));
    }
    if path == "sweep" {
        if let Value::Table(t) = value {
            let mut axes = Vec::new();
            if flatten_sweep(t, "", &mut axes).is_ok() {
                for (swept, values) in &axes {
                    let v = values.first().cloned().unwrap_or(Value::Integer(0));
                    check_key(table, source, swept, &v)
                        .map_err(|e| e.map_key(|_| format!("sweep.\"{swept}\"")))?;
                }
            }
        }
        return Ok(());
    }
    // The inputs of `[monte_carlo]` are checked when the study is made.
    let parts: Vec<&str> = path.split('.').collect();
    if parts[0] == "continuation" || parts[0] == "monte_carlo" || parts.iter().any(|p| p.is_empty())
    {
        return Ok(());
    }
    // The path alone, as a config of one key: serde meets an unknown key
    // before it misses the required ones.
    let mut probe = Table::new();
    let mut t = &mut probe;
    for part in &parts[..parts.len() - 1] {
        t = match t
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(Table::new()))
        {
            Value::Table(inner) => inner,
            _ => unreachable!("every entry on the way is a fresh table"),
        };
    }
    t.insert(parts[parts.len() - 1].to_string(), value.clone());
    let dimensionless = parts[0] == "dimensionless" || table.contains_key("dimensionless");
    let checked = if dimensionless {
        from_table::<RawDimensionlessConfig>(&probe, source).map(drop)
    } else {
        from_table::<RawConfig>(&probe, source).map(drop)
    };
    match checked {
        Err(e @ ConfigError::Invalid { .. }) if is_unknown(&e) => Err(e),
        _ => Ok(()),
    }
}

fn is_unknown(e: &ConfigError) -> bool {
    matches!(e, ConfigError::Invalid { message, .. } if message.starts_with("unknown key"))
}

/// A swept list stands for one of its values.
fn first(value: &Value) -> &Value {
    match value {
        Value::Array(a) if !a.is_empty() => &a[0],
        v => v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(table: &str, path: &str) -> Result<(), String> {
        let table: Table = toml::from_str(table).unwrap();
        check_key(&table, "x.toml", path, &Value::Integer(3000)).map_err(|e| e.to_string())
    }

    #[test]
    fn a_misspelt_key_is_named_with_the_keys_that_exist() {
        let e = check("", "operating.sped_rpm").unwrap_err();
        assert!(
            e.starts_with("x.toml: operating.sped_rpm: unknown key (expected"),
            "{e}"
        );
        assert!(e.contains("speed_rpm"), "{e}");
        assert!(check("", "operatin.speed_rpm")
            .unwrap_err()
            .contains("operatin: unknown key"));
    }

    #[test]
    fn known_keys_pass_whatever_the_rest_of_the_config() {
        for path in [
            "operating.speed_rpm",
            "mesh.damping_in_separation",
            "pitch_error.scale",
            "solver.steps_per_mesh_period",
            "title",
            "continuation.parameter",
        ] {
            assert_eq!(check("", path), Ok(()), "{path}");
        }
        // In the dimensionless form its own keys exist, the physical ones not.
        let dimensionless = "[dimensionless]\nomega = 1.0";
        assert_eq!(check(dimensionless, "dimensionless.f_n"), Ok(()));
        assert!(check(dimensionless, "operating.speed_rpm").is_err());
    }

    #[test]
    fn swept_paths_are_checked_as_the_paths_they_sweep() {
        assert_eq!(check("", "sweep.operating.speed_rpm"), Ok(()));
        let e = check("", "sweep.operating.sped_rpm").unwrap_err();
        assert!(
            e.starts_with("x.toml: sweep.operating.sped_rpm: unknown key"),
            "{e}"
        );
        let table: Table = toml::from_str("").unwrap();
        let sweep: Value = toml::from_str::<Table>("\"pitch_error.scal\" = [1, 2]")
            .map(Value::Table)
            .unwrap();
        let e = check_key(&table, "x.toml", "sweep", &sweep)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("x.toml: sweep.\"pitch_error.scal\": unknown key"),
            "{e}"
        );
    }
}
