//! A third sensor kind, present in test builds only (`SensorKind::Mast`: a
//! ground mast that watches but cannot capture). The whole pipeline — the
//! scenario file, free masks, fields, planning and the game — runs with it,
//! with no code beyond its enum value and its table entry in `world::sensor`.

use crate::fields::cpu::CpuBackend;
use crate::game::Game;
use crate::grid::CellGrid;
use crate::world::{Scenario, SensorKind};

#[test]
fn a_mast_runs_through_the_file_the_masks_and_the_game() {
    let text = include_str!("../../scenarios/figure2.toml").replacen(
        "kind = \"ugv\"",
        "kind = \"mast\"",
        1,
    );
    let mut scenario = Scenario::from_toml_str(&text, "figure2 with a mast").unwrap();
    let mast = scenario
        .world
        .sensors
        .iter()
        .position(|s| s.kind == SensorKind::Mast)
        .expect("the file's first sensor is a mast");
    let grid = CellGrid::new(&scenario);
    assert_eq!(grid.free.len(), 3);
    // Obstacles block a mast as they block a UGV.
    assert_eq!(
        grid.free_mask(SensorKind::Mast),
        grid.free_mask(SensorKind::Ugv)
    );
    assert_ne!(
        grid.free_mask(SensorKind::Mast),
        grid.free_mask(SensorKind::Uav)
    );

    scenario.game.duration = 1200.0;
    // Over a few seeds the mast must have seen targets that others pursued,
    // so the rule below is put to the test, and it must hold in every run.
    let mut tested = false;
    for seed in 1..=6 {
        let mut trace = Vec::new();
        let mut backend = CpuBackend::new();
        let game = Game::new(&scenario, &mut backend, seed, Some(&mut trace)).unwrap();
        let (summary, _) = game.run().unwrap();
        let records: Vec<serde_json::Value> = String::from_utf8(trace)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(records[0]["sensors"][mast]["kind"], "mast");
        for r in &records {
            let by_mast = r["sensor"] == mast;
            assert!(
                !(by_mast && (r["type"] == "capture" || r["task"] == "pursue")),
                "a mast cannot capture, so it never pursues or captures: {r}"
            );
        }
        let mast_saw = records
            .iter()
            .any(|r| r["type"] == "detection" && r["sensor"] == mast);
        tested |= mast_saw && summary.pursuits > 0;
    }
    assert!(tested, "no run had both a mast detection and a pursuit");
}

#[test]
fn a_mast_is_drawn_from_its_table_entry() {
    let text = include_str!("../../scenarios/figure2.toml").replacen(
        "kind = \"ugv\"",
        "kind = \"mast\"",
        1,
    );
    let mut scenario = Scenario::from_toml_str(&text, "figure2 with a mast").unwrap();
    scenario.game.duration = 60.0;
    let mut trace = Vec::new();
    let mut backend = CpuBackend::new();
    let game = Game::new(&scenario, &mut backend, 1, Some(&mut trace)).unwrap();
    let (_, state) = game.run().unwrap();
    let spec = SensorKind::Mast.spec();
    // The picture: its colour on the map and its label in the legend.
    let svg = crate::render::svg(&scenario, &state, None, "mast");
    assert!(
        svg.contains(&format!("fill=\"{}\"", spec.colour)),
        "no mast square"
    );
    assert!(
        svg.contains(&format!(">{}</text>", spec.label)),
        "no mast in the legend"
    );
    // The replay page: the kind table beside the trace names it.
    let page = crate::view::html(std::str::from_utf8(&trace).unwrap());
    assert!(page.contains(&format!(
        r#"{{"colour":"{}","label":"{}","name":"mast"}}"#,
        spec.colour, spec.label
    )));
}
