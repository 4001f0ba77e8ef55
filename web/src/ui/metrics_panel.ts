// The fit's numbers, in words a designer reads: what fraction pokes through, how much the
// cloth stretched, how close it sits; then where the time went.
import type { FitReport } from '../core/core';
import { el } from './dom';

// The core's timing keys (fit.cpp), in pipeline order.
const STAGE_LABELS: Record<string, string> = {
  weld: 'Weld seams',
  tet_volume: 'Garment volume (tets)',
  garment_bvh: 'Garment search tree',
  align_precompute: 'Alignment set-up',
  align_solve: 'Skeleton alignment',
  body_bvh: 'Body search tree',
  regions: 'Loading regions',
  adjust_precompute: 'Adjustment set-up',
  adjust: 'Contact and penetrations',
  adjust_match: '· matching',
  adjust_detect: '· penetration tests',
  adjust_solve: '· solves',
  ease: 'Girths (ease)',
  ease_detect: '· penetration tests',
  ease_solve: '· solves',
  metrics: 'Measure',
  total: 'Total in the core',
};

const pct = (x: number) => `${(100 * x).toFixed(1)} %`;
const mm = (x: number) => `${x.toFixed(1)} mm`;

/** `girthNames` names the report's girths (the core's targets, in order). */
export function renderMetrics(table: HTMLTableElement, report: FitReport | null, worker_ms: number | null, girthNames: string[] = []): void {
  table.replaceChildren();
  const section = (title: string) => table.append(el('tr', { class: 'section' }, el('td', { colspan: '2' }, title)));
  const row = (label: string, value: string, title = '', bad = false) =>
    table.append(el('tr', { title }, el('td', {}, label), el('td', bad ? { class: 'bad' } : {}, value)));
  if (!report) {
    row('No fit yet', '');
    return;
  }
  const m = report.metrics;
  if (m) {
    section('Quality');
    row('Garment inside the body', pct(m.garment_inside_body), 'Share of garment vertices more than 1 mm inside the body', m.garment_inside_body > 0.01);
    row('Body poking through', pct(m.body_poking_through), 'Share of covered body vertices outside the garment where the cloth runs under the skin', m.body_poking_through > 0.01);
    row('Body outside the garment', pct(m.body_outside_garment), 'Share of covered body vertices outside the garment, including parts beyond a folded edge (hands past a cuff, a neck above a collar)');
    row('Stretch, mean', pct(m.edge_strain_mean), 'Mean change of edge length against the input garment');
    row('Stretch, 95th pct.', pct(m.edge_strain_p95), '95 % of edges changed length by less than this', m.edge_strain_p95 > 0.25);
    row('Gap to the body, median', mm(m.gap_median_mm), 'Median distance of the garment to the body');
    row('Contact in loading regions', mm(m.loading_contact_mm), 'Mean distance to the body where the garment rests on it (shoulders, waist…)');
    row('Faces folded over', String(m.flipped_faces_local), 'Triangles turned over against the cloth around them (folds, spikes)', m.flipped_faces_local > 5);
    row('Cloth edges through the body', String(m.body_crossing_edges), 'Garment edges that cross a body triangle (fingers, ears between two cloth vertices)', m.body_crossing_edges > 3);
    row('Cloth edges through the cloth', String(m.self_crossing_edges_new), 'Garment edges that cross the garment where it did not as designed', m.self_crossing_edges_new > 0);
    // Only where the pose drives one part of the body into another (docs/metrics.md, the outer surface).
    if (m.body_buried_vertices > 0) row('Skin buried in the body', String(m.body_buried_vertices), 'Body vertices inside another part of the body (an arm pressed into the torso): the fit lies outside both parts and does not count this skin as uncovered');
  }
  if (report.warnings?.length) {
    section('Warnings');
    for (const w of report.warnings) table.append(el('tr', {}, el('td', { colspan: '2', class: 'warning' }, w)));
  }
  if (report.girths?.length) {
    section('Edited girths (fitted / target)');
    report.girths.forEach((g, i) =>
      row(girthNames[i] ?? `Girth ${i + 1}`, `${g.after_cm.toFixed(1)} / ${g.target_cm.toFixed(1)} cm`, `before the edit ${g.before_cm.toFixed(1)} cm, body ${g.body_cm.toFixed(1)} cm`),
    );
  }
  section('Time');
  const t = report.timings_ms ?? {};
  const keys = [...Object.keys(STAGE_LABELS).filter((k) => k in t), ...Object.keys(t).filter((k) => !(k in STAGE_LABELS))];
  for (const k of keys) row(STAGE_LABELS[k] ?? k, `${t[k].toFixed(0)} ms`, k === 'total' ? 'Time the core spent in this run (stages that were up to date are skipped)' : '');
  if (worker_ms !== null) row('This run (worker)', `${worker_ms.toFixed(0)} ms`, 'Wall time of the last run in the worker, cached stages skipped');
}
