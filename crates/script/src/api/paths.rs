//! Native path blocks: lines, arcs, splines, their composition and orientations.

use crate::values::{Res, Rotation, err, vec3};
use cotopp::math::Vec3;
use cotopp::task::segments::{NativePath, Orientation, Segment, Spline3};
use rhai::{Array, Dynamic, Engine};

/// Registers the native path blocks.
pub(super) fn register(e: &mut Engine) {
    e.register_fn("line", |a: Array, b: Array| -> Res<Segment> {
        Ok(Segment::line(vec3(&Dynamic::from(a), "line start")?, vec3(&Dynamic::from(b), "line end")?)?)
    });
    e.register_fn("arc", |c: Array, start: Array, axis: Array, angle: f64| -> Res<Segment> {
        Ok(Segment::arc(
            vec3(&Dynamic::from(c), "arc centre")?,
            vec3(&Dynamic::from(start), "arc start")?,
            vec3(&Dynamic::from(axis), "arc axis")?,
            angle,
        )?)
    });
    e.register_fn("spline", |pts: Array| -> Res<Segment> {
        let v: Res<Vec<Vec3>> = pts.iter().enumerate().map(|(k, p)| vec3(p, &format!("waypoint {}", k + 1))).collect();
        Ok(Segment::Spline(Spline3::new(&v?)?))
    });
    e.register_fn("compose", |parts: Array| -> Res<NativePath> {
        let mut segs = Vec::new();
        for (k, p) in parts.into_iter().enumerate() {
            let t = crate::values::kind(&p);
            segs.push(p.try_cast::<Segment>().map_or_else(
                || err(format!("compose: item {} is {t}, not a segment (line, arc or spline)", k + 1)),
                Ok,
            )?);
        }
        Ok(NativePath::compose(segs)?)
    });
    e.register_fn("slerp", |a: Rotation, b: Rotation| Orientation::slerp(a.0, b.0));
    e.register_fn("rotation_spline", |keys: Array| -> Res<Orientation> {
        let mut ks = Vec::new();
        for (k, r) in keys.into_iter().enumerate() {
            ks.push(
                r.try_cast::<Rotation>()
                    .map_or_else(|| err(format!("rotation_spline: key {} is not a rotation", k + 1)), |r| Ok(r.0))?,
            );
        }
        Ok(Orientation::spline(&ks)?)
    });
    e.register_fn("with_rotation", |p: NativePath, o: Orientation| {
        let mut p = p;
        p.orientation = o;
        p
    });
    e.register_fn("with_rotation", |p: NativePath, r: Rotation| {
        let mut p = p;
        p.orientation = Orientation::Constant(r.0);
        p
    });
    e.register_get("length", |p: &mut NativePath| p.length());
}
