// Live plots (uPlot): cable tensions with their limits, motor-side joint errors, payload estimate.
// Samples are kept for a fixed window and the charts are redrawn at a few hertz, not per message.
import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";

import type { CellSnapshot } from "../model/messages";
import { h } from "./dom";

const WINDOW_S = 30; // [s] visible history
const MAX_SAMPLES = 1500;
const REDRAW_MS = 200;
const PLOT_HEIGHT = 135; // [px] including the time axis
const CABLE_COLOURS = ["#4aa3ff", "#ff7a45", "#b38cff", "#3cd6c4", "#f25ca2", "#d9d14a", "#8fd14f", "#ff9f9f"];
const AXIS = { stroke: "#c8ced8", grid: { stroke: "#2a3038", width: 1 }, ticks: { stroke: "#2a3038", width: 1 }, font: "11px sans-serif" };
const TIME_AXIS = { ...AXIS, size: 26, space: 50 };
const VALUE_AXIS = { ...AXIS, size: 50, space: 22 };

class Series {
  readonly time: number[] = [];
  readonly values: (number | null)[][]; // null: no sample (uPlot draws a gap)
  constructor(count: number) {
    this.values = Array.from({ length: count }, () => []);
  }
  push(t: number, row: number[]): void {
    this.time.push(t);
    this.values.forEach((column, i) => {
      const v = row[i];
      column.push(v !== undefined && Number.isFinite(v) ? v : null);
    });
    const cutoff = t - WINDOW_S;
    let drop = 0;
    while (drop < this.time.length && (this.time[drop] < cutoff || this.time.length - drop > MAX_SAMPLES)) drop++;
    if (drop > 0) {
      this.time.splice(0, drop);
      this.values.forEach((column) => column.splice(0, drop));
    }
  }
  clear(): void {
    this.time.length = 0;
    this.values.forEach((column) => (column.length = 0));
  }
  data(): uPlot.AlignedData {
    return [this.time, ...this.values] as uPlot.AlignedData;
  }
}

export class PlotsPanel {
  readonly element: HTMLElement; // tensions and joint errors
  readonly payloadElement: HTMLElement;
  private readonly charts: { plot: uPlot | null; series: Series; host: HTMLElement; make: (w: number, h: number) => uPlot.Options }[] = [];
  private tension = new Series(10); // 8 cables + min + max
  private jointError = new Series(8);
  private payload = new Series(1);
  private cableCount = 8;
  private lastRedraw = 0;
  private lastStampNs = 0;

  constructor() {
    const tensionHost = h("div", { class: "plot", testid: "plot-tensions" });
    const errorHost = h("div", { class: "plot", testid: "plot-joint-errors" });
    const payloadHost = h("div", { class: "plot", testid: "plot-payload" });
    this.element = h(
      "section",
      { class: "panel plots", testid: "plots-panel" },
      h("h2", {}, "Cable tensions [N]"),
      tensionHost,
      h("h2", {}, "Motor position errors [deg]"),
      errorHost,
    );
    this.payloadElement = h("section", { class: "panel plots payload-plot" }, h("h2", {}, "Payload estimate [kg]"), payloadHost);
    const cableSeries = (n: number, unit: string): uPlot.Series[] =>
      Array.from({ length: n }, (_, i) => ({ label: `C${i + 1}`, stroke: CABLE_COLOURS[i % 8], width: 1.5, value: (_u: uPlot, v: number | null) => (v === null ? "–" : `${v.toFixed(1)} ${unit}`) }));
    this.charts.push(
      {
        host: tensionHost,
        series: this.tension,
        plot: null,
        make: (width, height) => ({
          width,
          height,
          legend: { show: true, live: false },
          scales: { x: { time: false } },
          axes: [TIME_AXIS, VALUE_AXIS],
          series: [
            { label: "t [s]" },
            ...cableSeries(8, "N"),
            { label: "min", stroke: "#ff3b30", dash: [6, 4], width: 1.5 },
            { label: "max", stroke: "#ff3b30", dash: [6, 4], width: 1.5 },
          ],
        }),
      },
      {
        host: errorHost,
        series: this.jointError,
        plot: null,
        make: (width, height) => ({
          width,
          height,
          legend: { show: true, live: false },
          scales: { x: { time: false } },
          axes: [TIME_AXIS, VALUE_AXIS],
          series: [{ label: "t [s]" }, ...cableSeries(8, "deg")],
        }),
      },
      {
        host: payloadHost,
        series: this.payload,
        plot: null,
        make: (width, height) => ({
          width,
          height,
          legend: { show: true, live: false },
          scales: { x: { time: false } },
          axes: [TIME_AXIS, VALUE_AXIS],
          series: [{ label: "t [s]" }, { label: "mass", stroke: "#ff4fd8", width: 2 }],
        }),
      },
    );
    const observer = new ResizeObserver(() => this.layout());
    observer.observe(this.element);
    observer.observe(this.payloadElement);
  }

  push(snapshot: CellSnapshot): void {
    const stamp = snapshot.stamp_ns;
    if (stamp > 0 && stamp < this.lastStampNs) {
      // Cell clock went back (restart): start over.
      this.tension.clear();
      this.jointError.clear();
      this.payload.clear();
    }
    this.lastStampNs = stamp;
    const t = stamp > 0 ? stamp / 1e9 : performance.now() / 1000;
    const cables = snapshot.cables;
    this.cableCount = cables.length;
    const min = cables.length ? Math.max(...cables.map((c) => c.tension_min)) : NaN;
    const max = cables.length ? Math.min(...cables.map((c) => c.tension_max)) : NaN;
    const tensions = Array.from({ length: 8 }, (_, i) => (i < cables.length ? cables[i].tension : NaN));
    this.tension.push(t, [...tensions, min, max]);
    const errors = snapshot.control?.joint_error ?? [];
    this.jointError.push(t, Array.from({ length: 8 }, (_, i) => (i < errors.length ? (errors[i] * 180) / Math.PI : NaN)));
    const payload = snapshot.payload;
    this.payload.push(t, [payload?.valid ? payload.mass : NaN]);
    const now = performance.now();
    if (now - this.lastRedraw >= REDRAW_MS) {
      this.lastRedraw = now;
      this.redraw();
    }
  }

  private redraw(): void {
    for (const chart of this.charts) {
      if (!chart.plot) this.create(chart);
      if (!chart.plot) continue;
      // Relative time axis: seconds before now.
      const data = chart.series.data();
      const times = data[0] as number[];
      const last = times.length ? times[times.length - 1] : 0;
      const relative = times.map((v) => v - last);
      chart.plot.setData([relative, ...data.slice(1)] as uPlot.AlignedData);
    }
    // Hide the series of cables the cell does not have.
    const tensionPlot = this.charts[0].plot;
    const errorPlot = this.charts[1].plot;
    for (let i = 0; i < 8; ++i) {
      const shown = i < this.cableCount;
      if (tensionPlot && tensionPlot.series[i + 1].show !== shown) tensionPlot.setSeries(i + 1, { show: shown });
      if (errorPlot && errorPlot.series[i + 1].show !== shown) errorPlot.setSeries(i + 1, { show: shown });
    }
  }

  private create(chart: (typeof this.charts)[number]): void {
    const width = chart.host.clientWidth;
    if (width < 50) return;
    chart.plot = new uPlot(chart.make(width, PLOT_HEIGHT), chart.series.data(), chart.host);
  }

  private layout(): void {
    for (const chart of this.charts) {
      const width = chart.host.clientWidth;
      if (width < 50) continue;
      if (chart.plot) chart.plot.setSize({ width, height: PLOT_HEIGHT });
      else this.create(chart);
    }
  }
}
