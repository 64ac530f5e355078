//! The variants of a `compare`: the `--vary KEY=V1,V2,…` flags parsed, and
//! their cartesian product, each setting written into the scenario text
//! (through `toml_edit`, so the normal scenario validation judges the result).
//!
//! Nothing here runs a game; `compare.rs` runs the variants.

use anyhow::{anyhow, bail, Context};
use marcopolo::world::{Scenario, SensorStrategy};
use std::path::Path;

/// The most variants one `compare` runs (the product of the flags' value counts).
pub(super) const MAX_VARIANTS: usize = 1000;

/// One `--vary KEY=V1,V2,…` flag.
#[derive(Debug, Clone)]
pub(super) struct Vary {
    /// The key as given, `section.key`.
    key: String,
    /// The key split at its dots: the tables from the top, then the key.
    path: Vec<String>,
    /// The values, in order.
    values: Vec<toml_edit::Value>,
}

/// One setting of the scenario: all the flags' values, one each.
#[derive(Debug, Clone)]
pub(super) struct Variant {
    /// `(key, value)` per flag, in flag order.
    pub(super) settings: Vec<(String, toml_edit::Value)>,
    /// Its name: the settings of the flags with several values (all the
    /// settings when no flag has several).
    pub(super) label: String,
    /// The validated scenario.
    pub(super) scenario: Scenario,
}

/// `key=value, key=value`, strings unquoted.
pub(super) fn label(settings: &[(String, toml_edit::Value)]) -> String {
    settings
        .iter()
        .map(|(k, v)| format!("{k}={}", show(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A value as a user typed it: strings without quotes.
fn show(v: &toml_edit::Value) -> String {
    match v.as_str() {
        Some(s) => s.to_string(),
        None => v.clone().decorated("", "").to_string(),
    }
}

/// A value as JSON.
pub(super) fn json_value(v: &toml_edit::Value) -> serde_json::Value {
    use toml_edit::Value as V;
    match v {
        V::String(s) => serde_json::json!(s.value()),
        V::Integer(i) => serde_json::json!(i.value()),
        V::Float(f) if f.value().is_finite() => serde_json::json!(f.value()),
        V::Boolean(b) => serde_json::json!(b.value()),
        other => serde_json::json!(show(other)),
    }
}

/// Splits `a,b,[c,d],"e,f"` at the commas outside brackets, braces and quotes.
fn split_values(text: &str) -> Vec<&str> {
    let mut parts = Vec::new();
    let (mut depth, mut quote, mut start) = (0i32, None::<char>, 0);
    for (i, c) in text.char_indices() {
        match (quote, c) {
            (Some(q), _) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                parts.push(&text[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&text[start..]);
    parts
}

/// A value: TOML when it parses as one (`true`, `3`, `0.5`, `"x"`, `[1, 2]`),
/// else the text as a string (`reward`).
fn parse_value(text: &str) -> toml_edit::Value {
    match text.parse::<toml_edit::Value>() {
        Ok(mut v) => {
            // Written with the document's usual spacing, `key = value`.
            v.decor_mut().clear();
            v
        }
        Err(_) => toml_edit::Value::from(text),
    }
}

/// Parses every `--vary` flag, refusing a key given twice.
pub(super) fn parse_varies(flags: &[String]) -> anyhow::Result<Vec<Vary>> {
    let varies = flags
        .iter()
        .map(|raw| parse_vary(raw))
        .collect::<anyhow::Result<Vec<_>>>()?;
    for (i, v) in varies.iter().enumerate() {
        if varies[..i].iter().any(|w| w.key == v.key) {
            bail!(
                "--vary {}: the key is given twice; list all its values in one flag",
                v.key
            );
        }
    }
    Ok(varies)
}

/// The settings of the flags with one value, which set the scenario for
/// every variant.
pub(super) fn fixed(varies: &[Vary]) -> Vec<(String, toml_edit::Value)> {
    varies
        .iter()
        .filter(|v| v.values.len() == 1)
        .map(|v| (v.key.clone(), v.values[0].clone()))
        .collect()
}

/// Parses one `--vary` flag.
fn parse_vary(raw: &str) -> anyhow::Result<Vary> {
    let (key, values) = raw.split_once('=').ok_or_else(|| {
        anyhow!("--vary {raw}: expected KEY=V1,V2,… (e.g. game.strategy=reward,static)")
    })?;
    let key = key.trim();
    let path: Vec<String> = key.split('.').map(|p| p.trim().to_string()).collect();
    if path.len() < 2 || path.iter().any(String::is_empty) {
        bail!(
            "--vary {raw}: the key {key:?} must name a scenario key as section.key \
             (e.g. game.strategy, pursuit.capture_radius, coverage.k)"
        );
    }
    if key == "game.seed" {
        bail!(
            "--vary {raw}: every variant runs the same seeds; choose them with --runs or --seeds"
        );
    }
    if values.trim().is_empty() {
        bail!("--vary {raw}: no values for {key}");
    }
    let values = split_values(values)
        .into_iter()
        .map(|v| {
            let v = v.trim();
            if v.is_empty() {
                bail!("--vary {raw}: an empty value for {key}");
            }
            Ok(parse_value(v))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok(Vary {
        key: key.to_string(),
        path,
        values,
    })
}

/// Sets `path` to `value` in the document, creating missing tables.
fn set_key(
    doc: &mut toml_edit::DocumentMut,
    path: &[String],
    value: &toml_edit::Value,
) -> anyhow::Result<()> {
    let (last, parents) = path.split_last().ok_or_else(|| anyhow!("an empty key"))?;
    let mut table: &mut dyn toml_edit::TableLike = doc.as_table_mut();
    for (i, part) in parents.iter().enumerate() {
        table = table
            .entry(part)
            .or_insert(toml_edit::table())
            .as_table_like_mut()
            .ok_or_else(|| {
                anyhow!(
                    "`{}` is not a table in the scenario (an array of tables or a value); only keys of tables can be varied",
                    path[..=i].join(".")
                )
            })?;
    }
    table.insert(last, toml_edit::Item::Value(value.clone()));
    Ok(())
}

/// The scenario text with these settings, validated.
fn apply(
    doc: &toml_edit::DocumentMut,
    settings: &[(&Vary, &toml_edit::Value)],
    origin: &Path,
) -> anyhow::Result<Scenario> {
    let mut doc = doc.clone();
    // `[game] strategy` is a preset of `deploy` and `idle`: a file's preset
    // would contradict a varied `deploy` or `idle`, so varying either (and
    // not the preset) compares the preset's spelled-out keys instead.
    let varies = |key: &str| settings.iter().any(|(v, _)| v.key == key);
    if (varies("game.deploy") || varies("game.idle")) && !varies("game.strategy") {
        if let Some(game) = doc.get_mut("game").and_then(|g| g.as_table_like_mut()) {
            if let Some(preset) = game.remove("strategy") {
                let spelled = preset.as_str().and_then(|p| {
                    let value = serde_json::Value::String(p.to_string());
                    serde_json::from_value::<SensorStrategy>(value).ok()
                });
                let Some(preset) = spelled else {
                    bail!(
                        "game.strategy: {preset} is not a preset (reward, static or random_walk)"
                    );
                };
                let (deploy, idle) = preset.spelled_out();
                let idle = idle.map(<&str>::from);
                if game.get("deploy").is_none() {
                    game.insert("deploy", toml_edit::value(deploy));
                }
                if let (Some(idle), None) = (idle, game.get("idle")) {
                    game.insert("idle", toml_edit::value(idle));
                }
            }
        }
    }
    for (vary, value) in settings {
        set_key(&mut doc, &vary.path, value)?;
    }
    let owned: Vec<(String, toml_edit::Value)> = settings
        .iter()
        .map(|(v, x)| (v.key.clone(), (*x).clone()))
        .collect();
    Ok(Scenario::from_toml_str(
        &doc.to_string(),
        &format!("{} with {}", origin.display(), label(&owned)),
    )?)
}

/// Every variant of the cartesian product, first flag outermost, each
/// validated; an error names the flag and value, or the combination.
pub(super) fn variants(
    doc: &toml_edit::DocumentMut,
    varies: &[Vary],
    origin: &Path,
) -> anyhow::Result<Vec<Variant>> {
    // Each value alone first, so that an error names exactly one flag's value.
    for vary in varies {
        for value in &vary.values {
            apply(doc, &[(vary, value)], origin).with_context(|| {
                format!("--vary {}={}: invalid scenario", vary.key, show(value))
            })?;
        }
    }
    let count = varies
        .iter()
        .try_fold(1usize, |n, v| n.checked_mul(v.values.len()))
        .filter(|&n| n <= MAX_VARIANTS);
    if count.is_none() {
        bail!("--vary: more than {MAX_VARIANTS} variants in the product of the flags' values");
    }
    let mut combos: Vec<Vec<usize>> = vec![vec![]];
    for vary in varies {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                (0..vary.values.len()).map(move |i| {
                    let mut c = c.clone();
                    c.push(i);
                    c
                })
            })
            .collect();
    }
    combos
        .into_iter()
        .map(|c| {
            let settings: Vec<(&Vary, &toml_edit::Value)> = varies
                .iter()
                .zip(&c)
                .map(|(v, &i)| (v, &v.values[i]))
                .collect();
            let owned: Vec<(String, toml_edit::Value)> = settings
                .iter()
                .map(|(v, x)| (v.key.clone(), (*x).clone()))
                .collect();
            let scenario = apply(doc, &settings, origin)
                .with_context(|| format!("variant {}: invalid scenario", label(&owned)))?;
            let varied: Vec<(String, toml_edit::Value)> = varies
                .iter()
                .zip(&owned)
                .filter(|(v, _)| v.values.len() > 1)
                .map(|(_, s)| s.clone())
                .collect();
            Ok(Variant {
                label: label(if varied.is_empty() { &owned } else { &varied }),
                settings: owned,
                scenario,
            })
        })
        .collect()
}
