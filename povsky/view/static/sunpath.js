// povsky view: the sun-path diagram (compass, today's path, the sun; drag the sun).
//
// A polar plot seen from above: north up, east right; the radius is the zenith angle
// (horizon at the rim).  Dragging anywhere picks the time of the path's nearest point.

const NS = "http://www.w3.org/2000/svg";

function el(name, attrs, parent) {
  const e = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

function xy(azimuth, elevation, r) {
  const a = azimuth * Math.PI / 180;
  const rho = r * (90 - Math.max(-5, elevation)) / 90;
  return [rho * Math.sin(a), -rho * Math.cos(a)];
}

export class SunPath {
  constructor(svg, onPick) {
    this.svg = svg;
    this.onPick = onPick;
    this.r = 80;
    this.frames = [];
    svg.setAttribute("viewBox", "-100 -100 200 200");
    el("circle", { cx: 0, cy: 0, r: this.r, class: "horizon" }, svg);
    for (const e of [30, 60]) el("circle", { cx: 0, cy: 0, r: this.r * (90 - e) / 90, class: "ring" }, svg);
    for (const [t, az] of [["N", 0], ["E", 90], ["S", 180], ["W", 270]]) {
      const [x, y] = xy(az, -14, this.r);
      const label = el("text", { x, y: y + 4, class: "compass" }, svg);
      label.textContent = t;
    }
    this.path = el("polyline", { class: "path", points: "" }, svg);
    this.sun = el("circle", { cx: 0, cy: 0, r: 6, class: "sun" }, svg);
    let dragging = false;
    const pick = (ev) => {
      const box = svg.getBoundingClientRect();
      const x = (ev.clientX - box.left) / box.width * 200 - 100;
      const y = (ev.clientY - box.top) / box.height * 200 - 100;
      let best = null;
      let dist = Infinity;
      for (const f of this.frames) {
        const [fx, fy] = xy(f.azimuth, f.elevation, this.r);
        const d = (fx - x) ** 2 + (fy - y) ** 2;
        if (d < dist) { dist = d; best = f; }
      }
      if (best) this.onPick(best.minute);
    };
    svg.addEventListener("pointerdown", (ev) => { dragging = true; svg.setPointerCapture(ev.pointerId); pick(ev); });
    svg.addEventListener("pointermove", (ev) => { if (dragging) pick(ev); });
    svg.addEventListener("pointerup", () => { dragging = false; });
  }

  setDay(frames) {
    this.frames = frames;
    this.path.setAttribute("points", frames.map((f) => xy(f.azimuth, f.elevation, this.r).join(",")).join(" "));
  }

  setSun(azimuth, elevation) {
    const [x, y] = xy(azimuth, elevation, this.r);
    this.sun.setAttribute("cx", x.toFixed(2));
    this.sun.setAttribute("cy", y.toFixed(2));
    this.sun.classList.toggle("below", elevation <= 0);
  }
}
