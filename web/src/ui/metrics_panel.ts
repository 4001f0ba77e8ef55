// The fit's numbers, in words a designer reads: what fraction pokes through, how much the
// cloth stretched, how close it sits; then where the time went.
import type { FitReport } from '../core/core';
import { el } from './dom';

const STAGE_LABELS: Record<string, string> = {
  prepare: 'Prepare (volume, trees)',
  align: 'Skeleton alignment',
  adjust: 'Local adjustment',
  metrics: 'Measure',
  total: 'Total in the core',
};

const pct = (x: number) => `${(100 * x).toFixed(1)} %`;
const mm = (x: number) => `${x.toFixed(1)} mm`;

export function renderMetrics(table: HTMLTableElement, report: FitReport | null, worker_ms: number | null): void {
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
    row('Body poking through', pct(m.body_outside_garment), 'Share of covered body vertices that lie outside the garment', m.body_outside_garment > 0.01);
    row('Stretch, mean', pct(m.edge_strain_mean), 'Mean change of edge length against the input garment');
    row('Stretch, 95th pct.', pct(m.edge_strain_p95), '95 % of edges changed length by less than this', m.edge_strain_p95 > 0.25);
    row('Gap to the body, median', mm(m.gap_median_mm), 'Median distance of the garment to the body');
    row('Contact in loading regions', mm(m.loading_contact_mm), 'Mean distance to the body where the garment rests on it (shoulders, waist…)');
    if (m.flipped_faces) row('Flipped faces', String(m.flipped_faces), 'Triangles turned inside out by the fit', true);
  }
  if (report.girths?.length) {
    section('Girths');
    report.girths.forEach((g, i) =>
      row(`Girth ${i + 1}`, `${g.after_cm.toFixed(1)} cm`, `before ${g.before_cm.toFixed(1)} cm, body ${g.body_cm.toFixed(1)} cm, target ${g.target_cm.toFixed(1)} cm`),
    );
  }
  section('Time');
  for (const [k, v] of Object.entries(report.timings_ms ?? {})) row(STAGE_LABELS[k] ?? k, `${v.toFixed(0)} ms`);
  if (worker_ms !== null) row('This run (worker)', `${worker_ms.toFixed(0)} ms`, 'Wall time of the last run in the worker, cached stages skipped');
}
