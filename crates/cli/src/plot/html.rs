//! `index.html`: the figures inline and an animation of the two arms carrying the
//! object in real time, with a time slider. One self-contained file (no network).
//! It is well-formed XML too (scripts in CDATA), so an XML parser can check it.

use super::motion::pose;
use cotopp::plan::Plan;

/// Animation frames over [0, T] (interpolated linearly in between).
const FRAMES: usize = 240;

#[derive(serde::Serialize)]
struct Frame {
    t: f64,
    arms: Vec<Vec<[f64; 3]>>,
    object: [f64; 3],
    grasps: Vec<[f64; 3]>,
}

#[derive(serde::Serialize)]
struct Data<'a> {
    task: &'a str,
    duration: f64,
    frames: Vec<Frame>,
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

pub fn page(plan: &Plan, svgs: &[(String, String)]) -> String {
    let v = |p: &cotopp::math::Vec3| [p.x, p.y, p.z];
    let frames = (0..=FRAMES)
        .map(|k| {
            let p = pose(plan, plan.duration() * k as f64 / FRAMES as f64);
            Frame {
                t: p.t,
                arms: p.arms.iter().map(|a| a.iter().map(v).collect()).collect(),
                object: v(&p.object),
                grasps: p.grasps.iter().map(v).collect(),
            }
        })
        .collect();
    let data = serde_json::to_string(&Data { task: &plan.task.name, duration: plan.duration(), frames })
        .expect("plain numbers serialise");
    let captions = [
        ("mvc.svg", "Maximum velocity curve of each arm and their lower envelope, the LBC (cf. the paper's fig. 5)."),
        (
            "phase-plane.svg",
            "The time-optimal ṡ(s) under the LBC with the integral curves and the switching points by kind (cf. fig. 6).",
        ),
        ("torques.svg", "Joint torques against time, limits dashed, saturated stretches bold (cf. fig. 7)."),
        ("joints.svg", "Joint positions and velocities against time."),
        ("motion.svg", "Top and side views of the arms and the object at several instants."),
    ];
    let mut figures = String::new();
    for (name, svg) in svgs {
        let caption = captions.iter().find(|c| c.0 == name).map_or("", |c| c.1);
        let body = svg.trim_start_matches(|c| c != '<').trim_start();
        let body = if body.starts_with("<?xml") { &body[body.find("?>").map_or(0, |i| i + 2)..] } else { body };
        figures.push_str(&format!(
            "<figure id=\"{}\">\n{}\n<figcaption>{} <a href=\"{}\">{}</a></figcaption>\n</figure>\n",
            escape(name),
            body.trim(),
            escape(caption),
            escape(name),
            escape(name)
        ));
    }
    let title = escape(&plan.task.name);
    format!(
        r##"<!DOCTYPE html>
<html xmlns="http://www.w3.org/1999/xhtml" lang="en">
<head>
<meta charset="utf-8"/>
<title>cotopp: {title}</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em auto; max-width: 1040px; color: #222; }}
figure {{ margin: 1.5em 0; }} figure svg {{ max-width: 100%; height: auto; }}
figcaption {{ font-size: 0.9em; color: #444; }}
#anim canvas {{ border: 1px solid #bbb; margin-right: 12px; }}
#controls {{ margin: 0.6em 0; }} #slider {{ width: 60%; vertical-align: middle; }}
</style>
</head>
<body>
<h1>cotopp plan: {title}</h1>
<p>T = {duration:.6} s, {nsw} switching point(s), grid N = {grid}.</p>
<section id="anim">
<h2>The motion</h2>
<div><canvas id="top" width="460" height="460"></canvas><canvas id="side" width="460" height="460"></canvas></div>
<div id="controls">
<button id="play" type="button">pause</button>
<select id="speed"><option value="1">real time</option><option value="0.25">¼ speed</option><option value="0.1">1/10 speed</option><option value="0.02">1/50 speed</option></select>
<input id="slider" type="range" min="0" max="{duration}" step="{step}" value="0"/>
<span id="clock">t = 0.0000 s</span>
</div>
<p>Left: top view (x right, y up). Right: side view from +x (y right, z up). Blue arm 1, red arm 2, black the object between its grasp points, grey its path.</p>
</section>
<h2>Figures</h2>
{figures}
<script type="application/json" id="data">{data}</script>
<script>
//<![CDATA[
(function () {{
  const D = JSON.parse(document.getElementById("data").textContent);
  const F = D.frames, T = D.duration;
  const colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];
  const views = [
    {{ canvas: document.getElementById("top"), p: (v) => [v[0], v[1]] }},
    {{ canvas: document.getElementById("side"), p: (v) => [v[1], v[2]] }},
  ];
  for (const view of views) {{
    let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    for (const f of F) for (const v of f.arms.flat().concat(f.grasps)) {{
      const q = view.p(v);
      for (let i = 0; i < 2; i++) {{ lo[i] = Math.min(lo[i], q[i]); hi[i] = Math.max(hi[i], q[i]); }}
    }}
    const span = Math.max(hi[0] - lo[0], hi[1] - lo[1], 0.1) * 1.15;
    view.c = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2];
    view.k = view.canvas.width / span;
  }}
  function lerp(a, b, w) {{ return a.map((x, i) => x + (b[i] - x) * w); }}
  function frameAt(t) {{
    const u = Math.min(Math.max(t / T, 0), 1) * (F.length - 1);
    const i = Math.min(Math.floor(u), F.length - 2), w = u - i, a = F[i], b = F[i + 1];
    return {{
      arms: a.arms.map((arm, k) => arm.map((v, j) => lerp(v, b.arms[k][j], w))),
      grasps: a.grasps.map((v, j) => lerp(v, b.grasps[j], w)),
      path: F.map((f) => f.object),
    }};
  }}
  function draw(t) {{
    const f = frameAt(t);
    for (const view of views) {{
      const g = view.canvas.getContext("2d"), W = view.canvas.width, H = view.canvas.height;
      const xy = (v) => {{ const q = view.p(v); return [W / 2 + (q[0] - view.c[0]) * view.k, H / 2 - (q[1] - view.c[1]) * view.k]; }};
      const line = (pts, colour, width) => {{
        g.strokeStyle = colour; g.lineWidth = width; g.beginPath();
        pts.forEach((v, i) => {{ const [x, y] = xy(v); if (i === 0) g.moveTo(x, y); else g.lineTo(x, y); }});
        g.stroke();
      }};
      g.clearRect(0, 0, W, H);
      line(f.path, "#999", 1);
      f.arms.forEach((arm, k) => {{
        line(arm, colours[k % colours.length], 5);
        g.fillStyle = "#333";
        for (const v of arm) {{ const [x, y] = xy(v); g.fillRect(x - 2, y - 2, 4, 4); }}
      }});
      line(f.grasps, "#000", 7);
    }}
    document.getElementById("clock").textContent = "t = " + t.toFixed(4) + " s";
  }}
  const slider = document.getElementById("slider"), play = document.getElementById("play"), speed = document.getElementById("speed");
  let t = 0, running = true, last = null;
  function tick(now) {{
    if (running && last !== null) {{
      t += (now - last) / 1000 * parseFloat(speed.value);
      if (t > T + 0.3 * T) t = 0;
      slider.value = Math.min(t, T);
      draw(Math.min(t, T));
    }}
    last = now;
    requestAnimationFrame(tick);
  }}
  slider.addEventListener("input", () => {{ t = parseFloat(slider.value); running = false; play.textContent = "play"; draw(t); }});
  play.addEventListener("click", () => {{ running = !running; play.textContent = running ? "pause" : "play"; }});
  draw(0);
  requestAnimationFrame(tick);
}})();
//]]>
</script>
</body>
</html>
"##,
        duration = plan.duration(),
        step = plan.duration() / 1000.0,
        nsw = plan.switches().len(),
        grid = plan.dynamics.s.len() - 1,
    )
}
