//! The SVG picture: the order in which the layers are drawn on the
//! [`Canvas`] (later ones on top).

use super::canvas::Canvas;
use super::clip::Area;
use super::{frame, heat, layers, legend, FieldOverlay};
use crate::game::FinalState;
use crate::world::Scenario;

/// The picture as SVG text. `title` names what is drawn (the scenario); the
/// title line adds the seed and the game time.
pub fn svg(
    scenario: &Scenario,
    state: &FinalState,
    overlay: Option<FieldOverlay>,
    title: &str,
) -> String {
    let world = &scenario.world;
    let area = Area::new(&world.area);
    let drawn = legend::Drawn::of(world, state);
    let mut canvas = Canvas::new(world, drawn.height(overlay.is_some()));
    canvas.open();
    canvas.out.push_str("<g clip-path=\"url(#map)\">\n");
    let scale = overlay.map(|kind| {
        let range = state
            .fields
            .as_ref()
            .and_then(|fields| heat::draw(&mut canvas, scenario, fields, kind));
        (kind, range, state.fields.is_some())
    });
    layers::area(&mut canvas, world);
    layers::zones(&mut canvas, world);
    layers::obstacles(&mut canvas, world);
    layers::cones(&mut canvas, scenario, &area, &state.cones);
    layers::trails(&mut canvas, &area, &state.targets);
    layers::detections(&mut canvas, &state.detections);
    layers::targets(&mut canvas, &state.targets);
    layers::sensors(&mut canvas, &state.sensors);
    canvas.out.push_str("</g>\n");
    frame::axes(&mut canvas);
    frame::title(&mut canvas, title, state.seed, state.time);
    frame::scale_bar(&mut canvas);
    legend::legend(&mut canvas, &drawn, scale);
    canvas.out.push_str("</svg>\n");
    canvas.out
}
