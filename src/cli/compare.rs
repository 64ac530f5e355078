//! `marcopolo compare`: one scenario under several settings, every variant on
//! the same seeds (common random numbers), with per-metric estimates and the
//! paired differences from the first variant.
//!
//! A variant is the scenario text with some `section.key` values replaced
//! (through `toml_edit`, so the normal scenario validation judges the result);
//! the runs go through batch's runner ([`super::batch::run_games`]).

use super::batch::{self, Metric, METRICS, NOTE_INTERVALS, NOTE_MEANS, NOTE_SHARES};
use super::BackendArg;
use anyhow::{anyhow, bail, Context};
use marcopolo::game::Summary;
use marcopolo::stats::{paired_difference_present, Estimate};
use marcopolo::world::Scenario;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `marcopolo compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// A scenario key `section.key` and its values; several flags make the
    /// cartesian product, and the first variant is the baseline.
    #[arg(long = "vary", value_name = "KEY=V1,V2,…", required = true)]
    pub vary: Vec<String>,
    /// Runs per variant, with seeds from the scenario's `[game] seed` upwards.
    #[arg(long, conflicts_with = "seeds")]
    pub runs: Option<u64>,
    /// Seeds `A..B` (half-open), the same for every variant.
    #[arg(long, value_parser = batch::parse_seeds)]
    pub seeds: Option<(u64, u64)>,
    /// Parallel runs (default: all cores); the results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Field backend of every run.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: BackendArg,
    /// Print one JSON object instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Draw the shares per variant with 95% error bars as PNG.
    #[arg(long, value_name = "FILE.png")]
    pub png: Option<PathBuf>,
    /// The same chart as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
}

/// The metrics compared, in column order.
const COMPARED: [&str; 9] = [
    "capture_rate",
    "captures_by_pursuer",
    "detected_1",
    "detected_k_minus_1",
    "detected_k",
    "time_to_capture",
    "investigations",
    "investigation_success",
    "distance_per_sensor",
];

/// The most variants one `compare` runs (the product of the flags' value counts).
const MAX_VARIANTS: usize = 1000;

/// Footnote on the paired differences.
const NOTE_PAIRED: &str = "Differences: variant - baseline per seed, with a paired 95% interval (Student's t on the differences); a seed counts only where both runs have a value: for time to capture, where both captured something; for shares, where targets entered in both (investigation success: where both launched one). * marks an interval that excludes 0.";

/// One `--vary KEY=V1,V2,…` flag.
#[derive(Debug, Clone)]
struct Vary {
    /// The key as given, `section.key`.
    key: String,
    /// Its parts.
    path: Vec<String>,
    /// The values, in order.
    values: Vec<toml_edit::Value>,
}

/// One setting of the scenario: all the flags' values, one each.
#[derive(Debug, Clone)]
struct Variant {
    /// `(key, value)` per flag, in flag order.
    settings: Vec<(String, toml_edit::Value)>,
    /// Its name: the settings of the flags with several values (all the
    /// settings when no flag has several).
    label: String,
    /// The validated scenario.
    scenario: Scenario,
}

/// `key=value, key=value`, strings unquoted.
fn label(settings: &[(String, toml_edit::Value)]) -> String {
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
fn json_value(v: &toml_edit::Value) -> serde_json::Value {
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
fn variants(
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

/// Checks a chart path's extension before any run.
fn check_chart_path(path: &Path, ext: &str, flag: &str) -> anyhow::Result<()> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
    {
        Ok(())
    } else {
        bail!("{flag} {}: the file must end in .{ext}", path.display())
    }
}

/// Per variant and metric: the estimate, and the paired difference from the
/// baseline (`None` for the baseline itself).
struct Table {
    metrics: Vec<&'static Metric>,
    /// `[variant][metric]`.
    estimates: Vec<Vec<Option<Estimate>>>,
    /// `[variant][metric]`, row 0 empty.
    differences: Vec<Vec<Option<Estimate>>>,
}

fn table(runs: &[Vec<Summary>]) -> anyhow::Result<Table> {
    let metrics: Vec<&'static Metric> = METRICS
        .iter()
        .filter(|m| COMPARED.contains(&m.key))
        .collect();
    // values[variant][metric][seed]
    let values: Vec<Vec<Vec<Option<f64>>>> = runs
        .iter()
        .map(|r| {
            metrics
                .iter()
                .map(|m| r.iter().map(m.value).collect())
                .collect()
        })
        .collect();
    let mut estimates = Vec::new();
    let mut differences = Vec::new();
    for (v, per_metric) in values.iter().enumerate() {
        let mut e = Vec::new();
        let mut d = Vec::new();
        for (j, m) in metrics.iter().enumerate() {
            e.push(batch::estimate(&per_metric[j], m.name)?);
            if v > 0 {
                d.push(
                    paired_difference_present(&values[0][j], &per_metric[j])
                        .with_context(|| format!("{}: paired difference", m.name))?,
                );
            }
        }
        estimates.push(e);
        differences.push(d);
    }
    Ok(Table {
        metrics,
        estimates,
        differences,
    })
}

/// `mean ± half` with the metric's decimals; `(n=…)` where fewer than `runs`.
fn cell(e: Option<&Estimate>, m: &Metric, runs: usize, signed: bool) -> String {
    let Some(e) = e else {
        return "–".to_string();
    };
    let d = m.decimals;
    let mut s = if signed {
        format!("{:+.d$}", e.mean)
    } else {
        format!("{:.d$}", e.mean)
    };
    if let Some(h) = e.half_width {
        let _ = write!(s, " ± {h:.d$}");
    }
    if signed && e.excludes_zero() {
        s.push('*');
    }
    // n = 1 has no interval: its n is always shown.
    if e.n < runs || e.half_width.is_none() {
        let _ = write!(s, " (n={})", e.n);
    }
    s
}

pub fn run(args: CompareArgs) -> anyhow::Result<ExitCode> {
    let text = std::fs::read_to_string(&args.scenario)
        .with_context(|| format!("cannot read {}", args.scenario.display()))?;
    let base = Scenario::from_toml_str(&text, &args.scenario.display().to_string())
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
    let doc: toml_edit::DocumentMut = text
        .parse()
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
    let varies = args
        .vary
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
    if let Some(p) = &args.png {
        check_chart_path(p, "png", "--png")?;
    }
    if let Some(p) = &args.svg {
        check_chart_path(p, "svg", "--svg")?;
    }
    let variants = variants(&doc, &varies, &args.scenario)?;
    let (a, b) = batch::seed_range(&base, args.runs, args.seeds)?;
    let seeds: Vec<u64> = (a..b).collect();
    if seeds.is_empty() {
        bail!("no seeds in {a}..{b}");
    }
    // Flags with one value set the scenario for every variant.
    let fixed: Vec<(String, toml_edit::Value)> = varies
        .iter()
        .filter(|v| v.values.len() == 1)
        .map(|v| (v.key.clone(), v.values[0].clone()))
        .collect();

    let started = std::time::Instant::now();
    let work: Vec<(&Scenario, u64)> = variants
        .iter()
        .flat_map(|v| seeds.iter().map(move |&s| (&v.scenario, s)))
        .collect();
    let mut results = batch::run_games(&work, args.jobs, args.backend)?.into_iter();
    let mut runs: Vec<Vec<Summary>> = Vec::new();
    for v in &variants {
        let r = results
            .by_ref()
            .take(seeds.len())
            .collect::<anyhow::Result<Vec<_>>>()
            .with_context(|| format!("variant {}", v.label))?;
        runs.push(r);
    }
    let wall = started.elapsed().as_secs_f64();
    eprintln!(
        "{} variants × {} seeds = {} runs in {wall:.2} s",
        variants.len(),
        seeds.len(),
        work.len()
    );
    let table = table(&runs)?;

    if args.json {
        println!(
            "{}",
            to_json(&args.scenario, &fixed, &variants, (a, b), &table)
        );
    } else {
        print_tables(&args.scenario, &fixed, &variants, (a, b), &table);
    }
    if args.png.is_some() || args.svg.is_some() {
        let svg = chart(&variants, &table);
        if let Some(p) = &args.svg {
            std::fs::write(p, &svg).with_context(|| format!("cannot write {}", p.display()))?;
        }
        if let Some(p) = &args.png {
            std::fs::write(p, marcopolo::render::png(&svg, 1200)?)
                .with_context(|| format!("cannot write {}", p.display()))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn to_json(
    scenario: &Path,
    fixed: &[(String, toml_edit::Value)],
    variants: &[Variant],
    (a, b): (u64, u64),
    t: &Table,
) -> serde_json::Value {
    let metric_map = |row: &[Option<Estimate>]| -> serde_json::Map<String, serde_json::Value> {
        t.metrics
            .iter()
            .zip(row)
            .map(|(m, e)| (m.key.to_string(), serde_json::json!(e)))
            .collect()
    };
    let settings_json = |settings: &[(String, toml_edit::Value)]| {
        settings
            .iter()
            .map(|(k, x)| (k.clone(), json_value(x)))
            .collect::<serde_json::Map<String, serde_json::Value>>()
    };
    let variants_json: Vec<serde_json::Value> = variants
        .iter()
        .enumerate()
        .map(|(i, v)| {
            serde_json::json!({
                "index": i,
                "label": v.label,
                "baseline": i == 0,
                "settings": settings_json(&v.settings),
                "metrics": metric_map(&t.estimates[i]),
            })
        })
        .collect();
    let differences: Vec<serde_json::Value> = variants
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, v)| {
            serde_json::json!({
                "variant": i,
                "label": v.label,
                "baseline": 0,
                "metrics": metric_map(&t.differences[i]),
            })
        })
        .collect();
    let metrics: Vec<serde_json::Value> = t
        .metrics
        .iter()
        .map(|m| serde_json::json!({ "key": m.key, "name": m.name, "share": m.share }))
        .collect();
    serde_json::json!({
        "scenario": scenario.display().to_string(),
        "seeds": { "from": a, "to": b },
        "runs_per_variant": b - a,
        "fixed": settings_json(fixed),
        "level": marcopolo::stats::LEVEL,
        "metrics": metrics,
        "variants": variants_json,
        "differences": differences,
        "notes": [NOTE_INTERVALS, NOTE_SHARES, NOTE_MEANS, NOTE_PAIRED],
    })
}

fn print_tables(
    scenario: &Path,
    fixed: &[(String, toml_edit::Value)],
    variants: &[Variant],
    (a, b): (u64, u64),
    t: &Table,
) {
    let runs = (b - a) as usize;
    println!(
        "{}: {} variant{}, each on seeds {a}..{b} ({runs} run{}, the same seeds for all)",
        scenario.display(),
        variants.len(),
        if variants.len() == 1 { "" } else { "s" },
        if runs == 1 { "" } else { "s" },
    );
    if !fixed.is_empty() {
        println!("set for every variant: {}", label(fixed));
    }
    println!();
    let header: Vec<&str> = t.metrics.iter().map(|m| m.name).collect();
    println!("| # | variant | {} |", header.join(" | "));
    println!("|---|---|{}", "---|".repeat(header.len()));
    for (i, v) in variants.iter().enumerate() {
        let cells: Vec<String> = t
            .metrics
            .iter()
            .zip(&t.estimates[i])
            .map(|(m, e)| cell(e.as_ref(), m, runs, false))
            .collect();
        let base = if i == 0 { " (baseline)" } else { "" };
        println!("| {i} | {}{base} | {} |", v.label, cells.join(" | "));
    }
    if variants.len() > 1 {
        println!();
        println!("Paired differences from the baseline (variant 0):");
        println!();
        println!("| # | variant | {} |", header.join(" | "));
        println!("|---|---|{}", "---|".repeat(header.len()));
        for (i, v) in variants.iter().enumerate().skip(1) {
            let cells: Vec<String> = t
                .metrics
                .iter()
                .zip(&t.differences[i])
                .map(|(m, e)| cell(e.as_ref(), m, runs, true))
                .collect();
            println!("| {i} | {} | {} |", v.label, cells.join(" | "));
        }
    }
    println!();
    println!(
        "mean ± half-width of the 95% interval; (n=…) where fewer runs than seeds gave a value."
    );
    for note in [NOTE_INTERVALS, NOTE_SHARES, NOTE_MEANS, NOTE_PAIRED] {
        println!("{note}");
    }
}

/// Escapes text for SVG.
fn xml(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Colours of the variants, in order (repeating after ten).
const COLOURS: [&str; 10] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// The shares as grouped bars (one group per metric, one bar per variant)
/// with 95% error bars and a legend, as SVG text.
fn chart(variants: &[Variant], t: &Table) -> String {
    let shares: Vec<usize> = (0..t.metrics.len())
        .filter(|&j| t.metrics[j].share)
        .collect();
    let (left, right, top, bottom) = (60.0, 980.0, 50.0, 370.0);
    let legend_rows = variants.len();
    let height = bottom + 50.0 + 18.0 * legend_rows as f64 + 10.0;
    let y = |v: f64| bottom - (bottom - top) * v.clamp(0.0, 1.0);
    let mut out = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1000 {height}" width="1000" height="{height}" font-family="sans-serif">"#
    );
    let _ = write!(
        out,
        r#"<rect width="1000" height="{height}" fill="white"/>"#
    );
    let _ = write!(
        out,
        r#"<text x="500" y="25" font-size="18" text-anchor="middle">Shares per variant, mean with 95% interval (same seeds)</text>"#
    );
    for tick in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let ty = y(tick);
        let _ = write!(
            out,
            r##"<line x1="{left}" y1="{ty:.1}" x2="{right}" y2="{ty:.1}" stroke="#dddddd" stroke-width="1"/><text x="{}" y="{:.1}" font-size="12" text-anchor="end">{tick}</text>"##,
            left - 6.0,
            ty + 4.0
        );
    }
    let _ = write!(
        out,
        r#"<line x1="{left}" y1="{bottom}" x2="{right}" y2="{bottom}" stroke="black" stroke-width="1.5"/><line x1="{left}" y1="{top}" x2="{left}" y2="{bottom}" stroke="black" stroke-width="1.5"/>"#
    );
    let group = (right - left) / shares.len().max(1) as f64;
    let bar = group * 0.8 / variants.len().max(1) as f64;
    for (g, &j) in shares.iter().enumerate() {
        let x0 = left + g as f64 * group + group * 0.1;
        for (i, row) in t.estimates.iter().enumerate() {
            let Some(e) = &row[j] else { continue };
            let x = x0 + i as f64 * bar;
            let colour = COLOURS[i % COLOURS.len()];
            let _ = write!(
                out,
                r#"<rect x="{x:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{colour}"/>"#,
                y(e.mean),
                bar * 0.9,
                bottom - y(e.mean)
            );
            if let (Some(lo), Some(hi)) = (e.lo, e.hi) {
                let cx = x + bar * 0.45;
                let (ylo, yhi) = (y(lo), y(hi));
                let cap = (bar * 0.2).min(6.0);
                let _ = write!(
                    out,
                    r#"<path d="M{cx:.1} {ylo:.1}V{yhi:.1}M{:.1} {ylo:.1}H{:.1}M{:.1} {yhi:.1}H{:.1}" stroke="black" stroke-width="1.2" fill="none"/>"#,
                    cx - cap,
                    cx + cap,
                    cx - cap,
                    cx + cap
                );
            }
        }
        let _ = write!(
            out,
            r#"<text x="{:.1}" y="{}" font-size="13" text-anchor="middle">{}</text>"#,
            x0 + group * 0.4,
            bottom + 20.0,
            xml(t.metrics[j].name)
        );
    }
    for (i, v) in variants.iter().enumerate() {
        let ly = bottom + 45.0 + 18.0 * i as f64;
        let colour = COLOURS[i % COLOURS.len()];
        let base = if i == 0 { " (baseline)" } else { "" };
        let _ = write!(
            out,
            r#"<rect x="{left}" y="{:.1}" width="12" height="12" fill="{colour}"/><text x="{}" y="{:.1}" font-size="13">{}{base}</text>"#,
            ly - 10.0,
            left + 18.0,
            ly,
            xml(&v.label)
        );
    }
    out.push_str("</svg>\n");
    out
}
