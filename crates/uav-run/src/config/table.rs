//! Editing TOML tables the way config layers stack: a file merged over a preset, a dotted
//! `--set` key written into nested tables, a `--set` value read as TOML when it is TOML.

/// Writes every key of `over` into `base`, merging tables key by key (a value replaces,
/// a table merges).
pub fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// Sets the dotted `key` (`train.batch_size`) to `value`, creating the tables on the way
/// (and replacing a non-table in the way with one).
pub fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().expect("split yields at least one part");
    let mut t = table;
    for p in parts {
        let entry = t.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        t = entry.as_table_mut().expect("just made a table");
    }
    t.insert(last.to_string(), value);
}

/// A `--set` value: TOML syntax when it parses (numbers, booleans, arrays, quoted
/// strings), a bare string otherwise.
pub fn parse_value(v: &str) -> toml::Value {
    format!("v = {v}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(v.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_merge_and_values_parse() {
        let mut t: toml::Table = "a = 1\n[train]\nbatch_size = 20\nlr = 0.1\n".parse().unwrap();
        set_path(&mut t, "train.batch_size", parse_value("64"));
        set_path(&mut t, "a.b", parse_value("[1, 2]"));
        assert_eq!(t["train"]["batch_size"].as_integer(), Some(64));
        assert_eq!(t["train"]["lr"].as_float(), Some(0.1));
        assert_eq!(t["a"]["b"].as_array().map(Vec::len), Some(2));
        assert_eq!(parse_value("ddpg"), toml::Value::String("ddpg".into()));
        let over: toml::Table = "[train]\nlr = 0.2\n".parse().unwrap();
        merge(&mut t, &over);
        assert_eq!(t["train"]["lr"].as_float(), Some(0.2));
        assert_eq!(t["train"]["batch_size"].as_integer(), Some(64));
    }
}
