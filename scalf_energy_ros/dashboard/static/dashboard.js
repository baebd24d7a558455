// The dashboard page: one EventSource on /events, a JSON frame per update (dashboard/state.py).
// Plain script, no build step; the plots are uPlot's (static/vendor/uplot-1.6.32).
"use strict";

const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"];
const plots = {};
let lastFrameAt = 0;

function text(id, value, digits) {
  const el = document.getElementById(id);
  if (!el) return;
  if (value === null || value === undefined) { el.textContent = "–"; return; }
  el.textContent = (typeof value === "number" && digits !== undefined) ? value.toFixed(digits) : String(value);
}

function width(id) {
  const card = document.getElementById(id).closest(".plot, .card");
  return Math.max(300, (card ? card.clientWidth : 600) - 30);
}

window.addEventListener("resize", () => {
  for (const [id, entry] of Object.entries(plots)) {
    entry.plot.setSize({ width: width(id), height: 220 });
  }
});

function plot(id, title, xLabel, yLabel, names, colors) {
  const key = id + ":" + names.join(",");
  if (plots[id] && plots[id].key === key) return plots[id].plot;
  if (plots[id]) { plots[id].plot.destroy(); }
  const series = [{ label: xLabel }].concat(names.map((n, i) => ({
    label: n, stroke: colors[i % colors.length], width: 1.5, spanGaps: false })));
  const opts = {
    width: width(id), height: 220, series: series,
    scales: { x: { time: false } },
    axes: [{ label: xLabel }, { label: yLabel, size: 60 }],
    legend: { show: true, live: false },
  };
  const p = new uPlot(opts, [[]].concat(names.map(() => [])), document.getElementById(id));
  plots[id] = { key: key, plot: p };
  return p;
}

function show(frame) {
  const e = frame.estimate;
  document.getElementById("namespace").textContent = frame.namespace;
  document.title = "SCalf energy " + frame.namespace;
  if (e) {
    text("energy_cost", e.energy_cost, 1);
    text("predicted_energy_cost", e.predicted_energy_cost, 1);
    text("energy_cost_ratio", e.energy_cost_ratio, 3);
    text("energy_cost_since_start", e.energy_cost_since_start, 1);
    text("total_power", e.total_power, 1);
    text("mean_power", e.mean_power, 1);
    text("energy", e.energy, 1);
    text("distance", e.distance, 2);
    text("distance_source", e.distance_source);
    text("cycles_completed", e.cycles_completed);
    text("supply_mode", e.supply_mode);
    text("supply_power_kw", e.supply_power === null ? null : e.supply_power / 1000, 2);
    text("shaft_power_kw", e.shaft_power === null ? null : e.shaft_power / 1000, 2);
    text("supply_energy_cost", e.supply_energy_cost, 0);
    text("predicted_supply_energy_cost", e.predicted_supply_energy_cost, 0);
    text("hydraulic_efficiency_pct", e.hydraulic_efficiency === null ? null : 100 * e.hydraulic_efficiency, 1);
    text("samples_used", e.samples_used);
    text("samples_rejected", e.samples_rejected);
    text("gaps", e.gaps);
    text("samples_beyond_supply", e.samples_beyond_supply);
    const rows = frame.legs.map((n, i) => "<tr><td>" + escape(n) + "</td><td>" +
      (e.leg_energy[i] === null ? "–" : e.leg_energy[i].toFixed(1)) + " J</td><td>" +
      (e.leg_power[i] === null ? "–" : e.leg_power[i].toFixed(1)) + " W</td></tr>");
    document.getElementById("legs").innerHTML = rows.join("");
    document.body.dataset.estimateStamp = String(e.stamp);
  }
  const g = frame.gait;
  if (g) {
    text("step_length", g.step_length, 3); text("gait_cycle", g.gait_cycle, 3);
    text("step_height", g.step_height, 3); text("standing_height", g.standing_height, 3);
    text("duty_cycle", g.duty_cycle, 3); text("velocity", g.velocity, 3);
    text("support_model", g.support_model);
  }
  if (frame.legs.length) {
    plot("power_plot", "power", "s (0: latest estimate)", "W", frame.legs, COLORS)
      .setData([frame.power.t].concat(frame.power.legs));
    plot("cost_plot", "cost", "s (0: latest estimate)", "J/m", ["measured", "model"], ["#1f3a5f", "#999"])
      .setData([frame.cost.t, frame.cost.measured, frame.cost.model]);
  }
  const o = frame.optimizer;
  if (o) {
    let line = o.phase + ": trial " + o.trial + ", " + o.evaluations + " of " + o.budget +
      " gaits measured at " + Number(o.target_velocity).toFixed(2) + " m/s";
    if (o.best && o.best_energy_cost) {
      line += "; best " + Number(o.best_energy_cost).toFixed(1) + " J/m at S " +
        o.best.step_length.toFixed(3) + " m, T " + o.best.gait_cycle.toFixed(3) + " s, β " +
        o.best.duty_cycle.toFixed(3);
    }
    document.getElementById("optimizer").textContent = line;
    if (frame.trials.trial.length) {
      plot("trials_plot", "trials", "trial", "J/m", ["measured"], ["#1f3a5f"])
        .setData([frame.trials.trial, frame.trials.cost]);
    }
  }
  const items = Object.entries(frame.diagnostics).map(([name, d]) => {
    const cls = d.level >= 2 ? "error" : (d.level === 1 ? "warn" : "ok");
    return "<li class=\"" + cls + "\">" + escape(name) + ": " + escape(d.message) + "</li>";
  });
  document.getElementById("diagnostics").innerHTML = items.join("");
  text("frames", frame.server.frames);
  text("dropped", frame.server.dropped);
}

function escape(s) {
  return String(s).replace(/[&<>"']/g, c => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", "\"": "&quot;", "'": "&#39;" }[c]));
}

function connect() {
  const source = new EventSource("/events");
  const status = document.getElementById("status");
  source.onmessage = (msg) => {
    lastFrameAt = Date.now();
    status.textContent = "live"; status.className = "status live";
    show(JSON.parse(msg.data));
  };
  source.onerror = () => { status.textContent = "reconnecting"; status.className = "status stale"; };
}

setInterval(() => {
  if (lastFrameAt && Date.now() - lastFrameAt > 3000) {
    const status = document.getElementById("status");
    status.textContent = "no update for " + Math.round((Date.now() - lastFrameAt) / 1000) + " s";
    status.className = "status stale";
  }
}, 1000);
connect();
