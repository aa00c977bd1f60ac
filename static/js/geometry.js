// The sky geometry the satellite page draws: the right ascensions a cone of the axis
// covers, α unwrapped across 0°/360°, and the days a chart breaks its lines over.
//
// Plain ES module without imports or DOM access (the browser tests call it directly).

const RAD = Math.PI / 180;
const DAY_S = 86400;

/**
 * Half-width (deg) of the right ascensions covered by a spherical cap of angular radius
 * `r_deg` about an axis at declination `delta_deg`: asin(sin r / cos δ) (the cap's
 * tangent meridians), or null when the cap holds a celestial pole (r ≥ 90° − |δ|), where
 * every right ascension is covered.
 */
export function coneAlphaHalfWidthDeg(r_deg, delta_deg) {
  if (r_deg >= 90 - Math.abs(delta_deg)) return null;
  return Math.asin(Math.min(1, Math.sin(r_deg * RAD) / Math.cos(delta_deg * RAD))) / RAD;
}

/** `v` (deg) moved by a whole number of turns to within 180° of `ref` (unchanged without
 * a reference). */
export function nearestTurn(v, ref) {
  if (typeof v !== "number" || !Number.isFinite(v) || typeof ref !== "number") return v;
  return v + 360 * Math.round((ref - v) / 360);
}

/** `v` (deg) in [0°, 360°). */
export function wrap360(v) {
  return ((v % 360) + 360) % 360;
}

/**
 * α as plotted, for days in date order: `rec_alpha_plot_deg` and `alpha_plot_deg` are
 * `rec_alpha_deg` and `alpha_deg` moved by whole turns to within 180° of the day before
 * (the predicted one to the same day's recorded one, when there is one), so that an axis
 * crossing 0°/360° is drawn as the small motion it is. Returns whether any value moved.
 */
export function unwrapAlpha(days) {
  let ref = null;
  let moved = false;
  const num = (v) => typeof v === "number" && Number.isFinite(v);
  for (const d of days) {
    d.rec_alpha_plot_deg = nearestTurn(d.rec_alpha_deg, ref);
    d.alpha_plot_deg = nearestTurn(d.alpha_deg, num(d.rec_alpha_plot_deg) ? d.rec_alpha_plot_deg : ref);
    moved = moved || d.rec_alpha_plot_deg !== d.rec_alpha_deg || d.alpha_plot_deg !== d.alpha_deg;
    if (num(d.rec_alpha_plot_deg)) ref = d.rec_alpha_plot_deg;
    else if (num(d.alpha_plot_deg)) ref = d.alpha_plot_deg;
  }
  return moved;
}

/** Unix seconds of 00:00 UTC of `YYYY-MM-DD`. */
function dayStartS(date) {
  return Date.parse(`${date}T00:00:00Z`) / 1000;
}

/**
 * `days` (objects with a `date`, in date order) with an empty day `{date, gap: true}`
 * for every date missing between two of them, so that a chart breaks its lines over a gap
 * in the records rather than bridging it.
 */
export function withGapDays(days) {
  const out = [];
  for (const d of days) {
    const prev = out.length ? out[out.length - 1] : null;
    if (prev) {
      for (let t = dayStartS(prev.date) + DAY_S; t < dayStartS(d.date); t += DAY_S) {
        out.push({ date: new Date(t * 1000).toISOString().slice(0, 10), gap: true, flags: [], forecast: false, manoeuvre: false });
      }
    }
    out.push(d);
  }
  return out;
}
