// cdpr report: a self-contained HTML report (inline JS, no network) of a cdpr-recorder MCAP
// recording with the plots a control engineer looks at, interactive (uPlot, inlined: drag to zoom,
// wheel to zoom about the cursor, shift + drag to pan, double-click to reset, the values under the
// cursor in the legend), each with its static SVG below:
//   joint errors per motor (ControlStatus.e_q), cable tensions with their limits (SimTruth or
//   CableTension; limits from --cell or the recording's channel metadata), payload estimate vs
//   truth (PayloadEstimate vs SimTruth), Cartesian error SimTruth - PlatformSetpoint (same cycle),
//   SML alpha (ControlStatus.alpha), TDA polygon area and chosen lambda (ControlStatus), safety
//   state and stop events (SafetyState).
//   cdpr report RECORDING.mcap --out report.html [--cell romp] [--max-points 2000] [--json]
// Time axis: drive time [s] (message publish_time) from the first message. Every series is
// decimated on the fly (min/max per time bucket, buckets doubled as the recording grows) to at most
// --max-points points, so memory and file size are bounded whatever the recording length.

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cdpr/mcap/mcap_reader.hpp"
#include "cdpr/proto/recording.pb.h"
#include "cli_support.hpp"
#include "uplot_assets.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

// Min/max decimation with doubling buckets: at most 2 * capacity points.
class Decimator {
 public:
  explicit Decimator(std::size_t max_points) : capacity_(std::max<std::size_t>(2, max_points / 2)) {}

  void add(double t, double v) {
    if (!std::isfinite(t) || !std::isfinite(v)) return;
    if (!started_) {
      t0_ = t;
      started_ = true;
    }
    double x = std::max(0.0, t - t0_);
    auto index = static_cast<std::size_t>(x / width_);
    while (index >= capacity_) {
      merge();
      index = static_cast<std::size_t>(x / width_);
    }
    if (buckets_.size() <= index) buckets_.resize(index + 1);
    Bucket& b = buckets_[index];
    if (!b.used) {
      b = {true, t, v, t, v};
    } else {
      if (v < b.v_min) b = {true, t, v, b.t_max, b.v_max};
      if (v > b.v_max) b.t_max = t, b.v_max = v;
    }
    ++count_;
  }

  [[nodiscard]] nlohmann::json points() const {
    nlohmann::json out = nlohmann::json::array();
    for (const Bucket& b : buckets_) {
      if (!b.used) continue;
      if (b.t_min <= b.t_max) {
        out.push_back({round(b.t_min), b.v_min});
        if (b.t_max != b.t_min || b.v_max != b.v_min) out.push_back({round(b.t_max), b.v_max});
      } else {
        out.push_back({round(b.t_max), b.v_max});
        out.push_back({round(b.t_min), b.v_min});
      }
    }
    return out;
  }
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }

 private:
  struct Bucket {
    bool used{false};
    double t_min{0}, v_min{0}, t_max{0}, v_max{0};
  };
  static double round(double t) { return std::round(t * 1e6) / 1e6; }
  void merge() {
    std::vector<Bucket> merged((buckets_.size() + 1) / 2);
    for (std::size_t i = 0; i < buckets_.size(); ++i) {
      const Bucket& b = buckets_[i];
      if (!b.used) continue;
      Bucket& m = merged[i / 2];
      if (!m.used) {
        m = b;
        continue;
      }
      if (b.v_min < m.v_min) m.t_min = b.t_min, m.v_min = b.v_min;
      if (b.v_max > m.v_max) m.t_max = b.t_max, m.v_max = b.v_max;
    }
    buckets_ = std::move(merged);
    width_ *= 2.0;
  }

  std::size_t capacity_;
  double width_{0.002};  // [s] initial bucket: one drive cycle at 500 Hz
  bool started_{false};
  double t0_{0};
  std::vector<Bucket> buckets_;
  std::uint64_t count_{0};
};

struct Chart {
  std::string id;
  std::string title;
  std::string unit;
  std::vector<std::string> names;
  std::vector<Decimator> series;
  nlohmann::json limits = nlohmann::json::array();

  Chart(std::string id_, std::string title_, std::string unit_, std::vector<std::string> names_, std::size_t max_points)
      : id(std::move(id_)), title(std::move(title_)), unit(std::move(unit_)), names(std::move(names_)) {
    for (std::size_t i = 0; i < names.size(); ++i) series.emplace_back(max_points);
  }
  [[nodiscard]] std::uint64_t samples() const {
    std::uint64_t n = 0;
    for (const auto& s : series) n += s.count();
    return n;
  }
  [[nodiscard]] nlohmann::json json() const {
    nlohmann::json out{{"id", id}, {"title", title}, {"unit", unit}, {"limits", limits}};
    out["series"] = nlohmann::json::array();
    for (std::size_t i = 0; i < series.size(); ++i) {
      if (series[i].count() == 0) continue;
      out["series"].push_back({{"name", names[i]}, {"points", series[i].points()}});
    }
    return out;
  }
};

std::vector<std::string> motor_names(const char* prefix) {
  std::vector<std::string> names;
  for (int i = 1; i <= 8; ++i) names.push_back(std::string(prefix) + std::to_string(i));
  return names;
}

const char* state_name(int s) {
  switch (s) {
    case 0: return "NORMAL";
    case 1: return "STOPPING";
    case 2: return "STOPPED";
    case 3: return "FAULT";
    default: return "?";
  }
}
const char* category_name(int c) {
  switch (c) {
    case 1: return "STO";
    case 2: return "SS1";
    default: return "NONE";
  }
}

struct ReportArguments {
  std::string recording;
  std::string out;
  std::string cell;
  std::size_t max_points = 2000;
  bool json = false;
};

std::string html_page(const nlohmann::json& data);

void run(const ReportArguments& args) {
  if (args.max_points < 10 || args.max_points > 1'000'000) {
    throw CommandFailure("--max-points: " + std::to_string(args.max_points) + ", expected 10..1000000", 2);
  }
  const std::size_t n = args.max_points;
  Chart joint("joint_errors", "Joint errors e_q (ControlStatus)", "rad", motor_names("motor "), n);
  Chart tension("tensions", "Cable tensions", "N", motor_names("cable "), n);
  Chart payload("payload", "Payload mass: estimate vs truth", "kg", {"estimate (PayloadEstimate)", "truth (SimTruth)"}, n);
  Chart cartesian("cartesian_error", "Cartesian error SimTruth - PlatformSetpoint", "mm", {"x", "y", "z"}, n);
  Chart alpha("sml_alpha", "SML alpha (ControlStatus)", "-", motor_names("motor "), n);
  Chart area("tda_area", "TDA polygon area (ControlStatus)", "N^2", {"area"}, n);
  Chart lambda("tda_lambda", "TDA chosen lambda (ControlStatus)", "N", {"lambda 1", "lambda 2"}, n);
  Chart safety("safety", "Safety state (0 NORMAL, 1 STOPPING, 2 STOPPED, 3 FAULT)", "-", {"state"}, n);
  nlohmann::json events = nlohmann::json::array();

  std::optional<double> t0;
  std::map<std::string, std::string> metadata;
  bool tension_from_sensors = false;
  bool have_truth_tension = false;
  // Recent setpoints by cycle, to subtract from the truth of the same cycle.
  constexpr std::size_t kRing = 256;
  std::array<std::pair<std::uint64_t, std::array<double, 3>>, kRing> setpoints{};
  std::array<bool, kRing> setpoint_valid{};
  int last_state = -1;
  std::uint64_t messages = 0;

  recording::DriveState drive;
  recording::ControlStatus control;
  recording::SimTruth truth;
  recording::CableTension cable;
  recording::PayloadEstimate estimate;
  recording::PlatformSetpoint setpoint;
  recording::SafetyState state;

  auto parse = [](google::protobuf::Message& m, const mcap::MessageView& view) {
    if (!m.ParseFromArray(view.data.data(), static_cast<int>(view.data.size()))) {
      throw CommandFailure("recording: undecodable " + view.channel.topic + " message (sequence " +
                           std::to_string(view.sequence) + ")");
    }
  };
  mcap::ReadResult result;
  try {
    result = mcap::McapReader(args.recording).read([&](const mcap::MessageView& m) {
      ++messages;
      if (m.channel.message_encoding != "protobuf" || m.schema == nullptr) return;
      if (metadata.empty()) metadata = m.channel.metadata;
      const double stamp = static_cast<double>(m.publish_time) * 1e-9;
      if (!t0) t0 = stamp;
      const double t = stamp - *t0;
      const std::string& type = m.schema->name;
      if (type == "cdpr.recording.ControlStatus") {
        parse(control, m);
        for (int i = 0; i < control.e_q_size() && i < 8; ++i) joint.series[static_cast<std::size_t>(i)].add(t, control.e_q(i));
        for (int i = 0; i < control.alpha_size() && i < 8; ++i) alpha.series[static_cast<std::size_t>(i)].add(t, control.alpha(i));
        area.series[0].add(t, control.tda_polygon_area());
        for (int i = 0; i < control.lambda_size() && i < 2; ++i) lambda.series[static_cast<std::size_t>(i)].add(t, control.lambda(i));
      } else if (type == "cdpr.recording.SimTruth") {
        parse(truth, m);
        if (!tension_from_sensors) {
          have_truth_tension = true;
          for (int i = 0; i < truth.tension_size() && i < 8; ++i) tension.series[static_cast<std::size_t>(i)].add(t, truth.tension(i));
        }
        payload.series[1].add(t, truth.payload_mass());
        const std::size_t slot = truth.cycle() % kRing;
        if (setpoint_valid[slot] && setpoints[slot].first == truth.cycle() && truth.position_size() == 3) {
          for (int i = 0; i < 3; ++i) {
            cartesian.series[static_cast<std::size_t>(i)].add(t, 1000.0 * (truth.position(i) - setpoints[slot].second[static_cast<std::size_t>(i)]));
          }
        }
      } else if (type == "cdpr.recording.CableTension") {
        parse(cable, m);
        if (!have_truth_tension) {
          tension_from_sensors = true;
          for (int i = 0; i < cable.t_size() && i < 8; ++i) tension.series[static_cast<std::size_t>(i)].add(t, cable.t(i));
        }
      } else if (type == "cdpr.recording.PayloadEstimate") {
        parse(estimate, m);
        if (estimate.valid()) payload.series[0].add(t, estimate.payload_mass());
      } else if (type == "cdpr.recording.PlatformSetpoint") {
        parse(setpoint, m);
        if (setpoint.position_size() == 3) {
          const std::size_t slot = setpoint.cycle() % kRing;
          setpoints[slot] = {setpoint.cycle(), {setpoint.position(0), setpoint.position(1), setpoint.position(2)}};
          setpoint_valid[slot] = true;
        }
      } else if (type == "cdpr.recording.SafetyState") {
        parse(state, m);
        safety.series[0].add(t, state.state());
        if (state.state() != last_state) {
          nlohmann::json causes = nlohmann::json::array();
          for (const auto& c : state.causes()) causes.push_back(c.text());
          events.push_back({{"t", std::round(t * 1e6) / 1e6}, {"cycle", state.cycle()}, {"state", state_name(state.state())},
                            {"category", category_name(state.stop_category())}, {"causes", causes}});
          last_state = state.state();
        }
      } else if (type == "cdpr.recording.DriveState") {
        parse(drive, m);
      }
    });
  } catch (const mcap::McapError& error) {
    throw CommandFailure(std::string("recording: ") + error.what());
  }

  // Tension limits: --cell, else the recording's channel metadata.
  auto limit = [&](const char* key) -> std::optional<double> {
    const auto it = metadata.find(key);
    if (it == metadata.end()) return std::nullopt;
    try {
      return std::stod(it->second);
    } catch (...) {
      return std::nullopt;
    }
  };
  std::optional<double> t_min = limit("tension_min"), t_max = limit("tension_max"), t_trip = limit("tension_trip");
  std::string limit_source = "recording";
  if (!args.cell.empty()) {
    const CellModel cell = load_cell_argument(args.cell);
    t_min = cell.tension.min;
    t_max = cell.tension.max;
    t_trip = cell.tension.trip;
    limit_source = "cell " + cell.name;
  }
  if (t_min) tension.limits.push_back({{"name", "t_min"}, {"value", *t_min}});
  if (t_max) tension.limits.push_back({{"name", "t_max"}, {"value", *t_max}});
  if (t_trip && *t_trip > 0) tension.limits.push_back({{"name", "trip"}, {"value", *t_trip}});
  tension.title += tension_from_sensors ? " (CableTension sensors)" : " (SimTruth)";

  nlohmann::json data;
  data["recording"] = std::filesystem::path(args.recording).filename().string();
  data["cell"] = metadata.count("cell") ? metadata["cell"] : "";
  data["messages"] = messages;
  data["complete"] = result.complete;
  data["limits_from"] = limit_source;
  data["charts"] = nlohmann::json::array();
  nlohmann::json counts;
  for (const Chart* c : {&joint, &tension, &payload, &cartesian, &alpha, &area, &lambda, &safety}) {
    data["charts"].push_back(c->json());
    counts[c->id] = c->samples();
  }
  data["events"] = events;
  std::ofstream out(args.out);
  if (!out) throw CommandFailure("--out: cannot write '" + args.out + "'");
  out << html_page(data);
  out.close();
  if (!out) throw CommandFailure("--out: write to '" + args.out + "' failed");
  if (args.json) {
    print_json({{"out", args.out}, {"messages", messages}, {"complete", result.complete}, {"samples", counts},
                {"events", events.size()}});
  } else {
    std::printf("report: %s (%llu messages, %zu stop events)\n", args.out.c_str(),
                static_cast<unsigned long long>(messages), events.size());
  }
}

void setup(CLI::App& cmd) {
  auto args = std::make_shared<ReportArguments>();
  cmd.add_option("recording", args->recording, "MCAP recording of cdpr-recorder")->required()->check(CLI::ExistingFile);
  cmd.add_option("--out", args->out, "HTML file to write")->required();
  cmd.add_option("--cell", args->cell, "cell file or reference cell name for the tension limits (default: the recording's)");
  cmd.add_option("--max-points", args->max_points, "maximum points per plotted series (default 2000)");
  cmd.add_flag("--json", args->json, "print one JSON object");
  cmd.callback([args] { run(*args); });
}

const CommandRegistration registration{"report", "HTML report (plots) of an MCAP recording", &setup};

std::string html_page(const nlohmann::json& data) {
  // "</" must not appear inside the inline script.
  std::string json = data.dump();
  for (std::size_t pos = 0; (pos = json.find("</", pos)) != std::string::npos; pos += 3) json.replace(pos, 2, "<\\/");
  std::string page = R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>cdpr report</title>
<style>
body{font-family:sans-serif;margin:16px;background:#fafafa;color:#222}
h1{font-size:20px}.meta{color:#555;font-size:13px}
.chart{background:#fff;border:1px solid #ddd;margin:12px 0;padding:8px}
.chart h2{font-size:15px;margin:0 0 4px}
svg text{font-size:11px;fill:#333}
.legend span{display:inline-block;margin-right:12px;font-size:12px}
.legend i{display:inline-block;width:14px;height:3px;margin-right:4px;vertical-align:middle}
table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px 6px;text-align:left}
.empty{color:#a00;font-size:13px}
details.static summary{font-size:12px;color:#555;cursor:pointer}
.uplot{font-family:sans-serif}.uplot .u-legend{font-size:12px}
</style><style>@UPLOT_CSS@</style></head><body>
<h1>cdpr recording report</h1>
<div class="meta" id="meta"></div>
<div id="charts"></div>
<h2 style="font-size:15px">Stop events (SafetyState changes)</h2>
<table id="events"><tr><th>t [s]</th><th>cycle</th><th>state</th><th>category</th><th>causes</th></tr></table>
<script id="report-data" type="application/json">@DATA@</script>
<script>@UPLOT_JS@</script>
<script>
(function(){
const data = JSON.parse(document.getElementById('report-data').textContent);
const colors = ['#1f77b4','#ff7f0e','#2ca02c','#d62728','#9467bd','#8c564b','#e377c2','#7f7f7f'];
const NS = 'http://www.w3.org/2000/svg';
function el(name, attrs, parent){const e=document.createElementNS(NS,name);for(const k in attrs)e.setAttribute(k,attrs[k]);if(parent)parent.appendChild(e);return e;}
function ticks(lo, hi, n){const span=hi-lo||1;const step0=span/n;const mag=Math.pow(10,Math.floor(Math.log10(step0)));
  const step=[1,2,5,10].map(m=>m*mag).find(s=>s>=step0);const out=[];for(let v=Math.ceil(lo/step)*step;v<=hi+1e-12;v+=step)out.push(+v.toPrecision(12));return out;}
document.getElementById('meta').textContent = 'recording ' + data.recording + (data.cell ? ', cell ' + data.cell : '') +
  ', ' + data.messages + ' messages' + (data.complete ? '' : ' (file incomplete)') + ', tension limits from ' + data.limits_from;
// The interactive plot of a chart (uPlot): every series and limit joined on one time axis (gaps
// spanned), drag to zoom, wheel to zoom about the cursor, shift + drag to pan, double-click resets.
function interactivePlot(target, chart, tmin, tmax, width) {
  const tables = chart.series.map(s => [s.points.map(p => p[0]), s.points.map(p => p[1])]);
  for (const l of chart.limits) tables.push([[tmin, tmax], [l.value, l.value]]);
  const joined = uPlot.join(tables);
  // The legend's readout: the series at the cursor's time, interpolated between its own points
  // (each series is decimated on its own, so the joined table has gaps).
  const readout = (u, v, sidx, idx) => {
    if (idx == null) return '-';
    if (v != null) return v.toPrecision(5);
    const xs = u.data[0], ys = u.data[sidx];
    let a = idx, b = idx;
    while (a >= 0 && ys[a] == null) --a;
    while (b < ys.length && ys[b] == null) ++b;
    if (a < 0 || b >= ys.length) return '-';
    const f = (xs[idx] - xs[a]) / (xs[b] - xs[a]);
    return (ys[a] + f * (ys[b] - ys[a])).toPrecision(5);
  };
  const series = [{label: 'drive time [s]', value: (u, v) => v == null ? '-' : v.toFixed(3)}];
  // The safety state holds until it changes: drawn as steps.
  const stepped = chart.id === 'safety' ? uPlot.paths.stepped({align: 1}) : undefined;
  chart.series.forEach((s, i) => series.push({label: s.name, stroke: colors[i % colors.length], width: 1.2, spanGaps: true,
    value: readout, paths: stepped}));
  for (const l of chart.limits) series.push({label: l.name, stroke: '#c00', dash: [6, 4], width: 1, spanGaps: true, value: readout});
  let pan = null;
  const plot = new uPlot({
    width: width, height: 260, series: series,
    scales: {x: {time: false}},
    axes: [{label: 'drive time [s]'}, {label: chart.unit, size: 70}],
    cursor: {drag: {x: true, y: false, setScale: true}, bind: {mousedown: (u, targ, handler) => e => {
      if (e.shiftKey) return null; // shift + drag pans (below)
      return handler(e);
    }}},
    hooks: {ready: [u => {
      const over = u.over;
      over.addEventListener('wheel', e => {
        e.preventDefault();
        const {min, max} = u.scales.x; const at = u.posToVal(e.offsetX, 'x');
        const k = e.deltaY < 0 ? 0.8 : 1.25;
        u.setScale('x', {min: at - (at - min) * k, max: at + (max - at) * k});
      }, {passive: false});
      over.addEventListener('mousedown', e => {
        if (!e.shiftKey) return;
        pan = {x: e.clientX, min: u.scales.x.min, max: u.scales.x.max};
        const move = m => { if (!pan) return; const dt = (m.clientX - pan.x) / u.over.clientWidth * (pan.max - pan.min);
          u.setScale('x', {min: pan.min - dt, max: pan.max - dt}); };
        const up = () => { pan = null; document.removeEventListener('mousemove', move); document.removeEventListener('mouseup', up); };
        document.addEventListener('mousemove', move); document.addEventListener('mouseup', up);
      });
    }]},
  }, joined, target);
  return plot;
}
const charts = {};
window.cdprCharts = charts;
const container = document.getElementById('charts');
for (const chart of data.charts) {
  const div = document.createElement('div'); div.className = 'chart'; div.dataset.chart = chart.id;
  const h = document.createElement('h2'); h.textContent = chart.title + ' [' + chart.unit + ']'; div.appendChild(h);
  container.appendChild(div);
  const interactive = document.createElement('div'); interactive.className = 'interactive'; div.appendChild(interactive);
  const details = document.createElement('details'); details.className = 'static';
  const summary = document.createElement('summary'); summary.textContent = 'static plot (SVG)'; details.appendChild(summary);
  div.appendChild(details);
  const W = 900, H = 260, L = 70, R = 10, T = 10, B = 30;
  const svg = el('svg', {width: W, height: H, class: 'plot', 'data-chart': chart.id}, details);
  let tmin = Infinity, tmax = -Infinity, vmin = Infinity, vmax = -Infinity;
  for (const s of chart.series) for (const p of s.points) {tmin=Math.min(tmin,p[0]);tmax=Math.max(tmax,p[0]);vmin=Math.min(vmin,p[1]);vmax=Math.max(vmax,p[1]);}
  for (const l of chart.limits) {vmin=Math.min(vmin,l.value);vmax=Math.max(vmax,l.value);}
  if (!isFinite(tmin)) {const p=document.createElement('div');p.className='empty';p.textContent='no data in this recording';div.appendChild(p);continue;}
  if (tmax === tmin) tmax = tmin + 1;
  if (vmax === vmin) {vmax += 1; vmin -= 1;}
  const pad = 0.05 * (vmax - vmin); vmin -= pad; vmax += pad;
  const x = t => L + (t - tmin) / (tmax - tmin) * (W - L - R);
  const y = v => T + (vmax - v) / (vmax - vmin) * (H - T - B);
  el('rect', {x: L, y: T, width: W-L-R, height: H-T-B, fill: 'none', stroke: '#999'}, svg);
  for (const v of ticks(vmin, vmax, 5)) {el('line',{x1:L,x2:W-R,y1:y(v),y2:y(v),stroke:'#eee'},svg);const t=el('text',{x:L-4,y:y(v)+4,'text-anchor':'end'},svg);t.textContent=v;}
  for (const v of ticks(tmin, tmax, 8)) {const t=el('text',{x:x(v),y:H-B+14,'text-anchor':'middle'},svg);t.textContent=v;}
  const xl = el('text',{x:W-R,y:H-2,'text-anchor':'end'},svg); xl.textContent='drive time [s]';
  chart.limits.forEach((l, i) => {el('line',{x1:L,x2:W-R,y1:y(l.value),y2:y(l.value),stroke:'#c00','stroke-dasharray':'6 4',class:'limit'},svg);
    const t=el('text',{x:W-R-4,y:y(l.value)-3,'text-anchor':'end',fill:'#c00'},svg);t.textContent=l.name+' '+l.value;});
  const legend = document.createElement('div'); legend.className = 'legend';
  chart.series.forEach((s, i) => {
    const d = s.points.map((p, k) => (k ? 'L' : 'M') + x(p[0]).toFixed(1) + ' ' + y(p[1]).toFixed(1)).join(' ');
    el('path', {d: d, fill: 'none', stroke: colors[i % colors.length], 'stroke-width': 1.2, class: 'series', 'data-points': s.points.length}, svg);
    const span = document.createElement('span'); const sw = document.createElement('i'); sw.style.background = colors[i % colors.length];
    span.appendChild(sw); span.appendChild(document.createTextNode(s.name)); legend.appendChild(span);
  });
  if (chart.id === 'safety') for (const e of data.events) el('circle',{cx:x(e.t),cy:y({NORMAL:0,STOPPING:1,STOPPED:2,FAULT:3}[e.state]),r:4,fill:'#c00',class:'event'},svg);
  details.appendChild(legend);
  charts[chart.id] = interactivePlot(interactive, chart, tmin, tmax, W);
}
const table = document.getElementById('events');
for (const e of data.events) {const tr=document.createElement('tr');for(const v of [e.t,e.cycle,e.state,e.category,e.causes.join('; ')]){const td=document.createElement('td');td.textContent=v;tr.appendChild(td);}table.appendChild(tr);}
document.body.dataset.rendered = 'true';
})();
</script></body></html>
)HTML";
  page.replace(page.find("@UPLOT_CSS@"), 11, kUplotStyle);
  page.replace(page.find("@UPLOT_JS@"), 10, kUplotScript);
  page.replace(page.find("@DATA@"), 6, json);  // last: the recording's text never reaches a find
  return page;
}

}  // namespace
}  // namespace cdpr::tools
