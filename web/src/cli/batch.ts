// garment-fit batch: every garment of a folder on every body of another, on all cores, resumable
// (finished pairs are skipped), atomic outputs, a summary CSV; --shard K/N takes the K-th of N
// disjoint slices of the pairs so that an array job on a batch engine can split a catalogue.
import { existsSync, mkdirSync, readdirSync, readFileSync, unlinkSync } from 'node:fs';
import { availableParallelism } from 'node:os';
import { basename, extname, join } from 'node:path';
import { Worker } from 'node:worker_threads';
import type { FitReport } from '../core/core';
import { parseArgs, one, UsageError } from './args';
import { writeAtomic, type FitJob } from './fit_job';

interface Pair {
  garment: string;
  body: string;
  job: FitJob;
}

interface Outcome {
  pair: Pair;
  ok: boolean;
  ms: number;
  report?: FitReport;
  error?: string;
}

const stem = (f: string) => basename(f, extname(f));

function listDir(dir: string, what: string): string[] {
  try {
    return readdirSync(dir).sort();
  } catch {
    throw new UsageError(`${what} folder ${dir} does not exist`);
  }
}

/** Bodies: rigged glTF files, or OBJ files with a `<name>.skeleton.json` beside them. */
function findBodies(dir: string): { name: string; path: string; skeleton?: string }[] {
  const files = listDir(dir, 'bodies');
  const out = new Map<string, { name: string; path: string; skeleton?: string }>();
  for (const f of files) {
    const ext = extname(f).toLowerCase();
    const name = stem(f);
    if (ext === '.glb' || ext === '.gltf') out.set(name, { name, path: join(dir, f) });
  }
  for (const f of files) {
    const name = stem(f);
    if (extname(f).toLowerCase() !== '.obj' || out.has(name)) continue;
    const skeleton = join(dir, `${name}.skeleton.json`);
    if (existsSync(skeleton)) out.set(name, { name, path: join(dir, f), skeleton });
  }
  return [...out.values()].sort((a, b) => (a.name < b.name ? -1 : 1));
}

function parseShard(s: string | undefined): [number, number] {
  if (!s) return [1, 1];
  const m = /^(\d+)\/(\d+)$/.exec(s);
  const k = m ? Number(m[1]) : NaN, n = m ? Number(m[2]) : NaN;
  if (!(n >= 1 && k >= 1 && k <= n)) throw new UsageError(`--shard ${s}: expected K/N with 1 <= K <= N`);
  return [k, n];
}

const CSV_COLUMNS = ['garment', 'body', 'status', 'ms', 'garment_inside_body', 'body_outside_garment',
  'body_poking_through', 'edge_strain_mean', 'edge_strain_p95', 'flipped_faces', 'flipped_faces_local', 'body_crossing_edges',
  'self_crossing_edges_new', 'loading_contact_mm', 'error'] as const;

function csvRow(o: { garment: string; body: string; ok: boolean; ms: number; report?: FitReport; error?: string }): string {
  const m = o.report?.metrics;
  const cells = [o.garment, o.body, o.ok ? 'ok' : 'error', o.ms.toFixed(0),
    m?.garment_inside_body, m?.body_outside_garment, m?.body_poking_through, m?.edge_strain_mean, m?.edge_strain_p95,
    m?.flipped_faces, m?.flipped_faces_local, m?.body_crossing_edges, m?.self_crossing_edges_new, m?.loading_contact_mm, o.error ?? ''];
  return cells.map((c) => {
    const s = c === undefined ? '' : String(c);
    return /[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
  }).join(',');
}

export async function batchCommand(argv: string[]): Promise<void> {
  const args = parseArgs(argv, ['garments', 'bodies', 'out', 'garment-skeleton', 'format', 'jobs', 'shard'], ['auto-skeleton']);
  const garmentsDir = one(args, 'garments'), bodiesDir = one(args, 'bodies'), outDir = one(args, 'out');
  if (!garmentsDir || !bodiesDir || !outDir) throw new UsageError('batch needs --garments DIR, --bodies DIR and --out DIR');
  const format = one(args, 'format') ?? 'obj';
  if (format !== 'obj' && format !== 'glb') throw new UsageError(`--format ${format}: expected obj or glb`);
  const [k, n] = parseShard(one(args, 'shard'));
  const jobs = Number(one(args, 'jobs') ?? availableParallelism());
  if (!(jobs >= 1)) throw new UsageError('--jobs must be a positive number');

  const garments = listDir(garmentsDir, 'garments').filter((f) => ['.obj', '.glb', '.gltf'].includes(extname(f).toLowerCase()));
  const bodies = findBodies(bodiesDir);
  if (!garments.length) throw new UsageError(`no garments (.obj, .glb, .gltf) in ${garmentsDir}`);
  if (!bodies.length) throw new UsageError(`no bodies (rigged .glb/.gltf, or .obj with <name>.skeleton.json) in ${bodiesDir}`);

  const all: Pair[] = [];
  for (const g of garments)
    for (const b of bodies) {
      const base = join(outDir, `${stem(g)}__${b.name}`);
      all.push({
        garment: stem(g), body: b.name,
        job: { garment: join(garmentsDir, g), body: b.path, bodySkeleton: b.skeleton, out: `${base}.${format}`,
          report: `${base}.report.json`, garmentSkeleton: one(args, 'garment-skeleton'), autoSkeleton: args.flags.has('auto-skeleton') },
      });
    }
  const mine = all.filter((_, i) => i % n === k - 1);
  // Temporary files of a run that was killed mid-write are never outputs: clear them.
  mkdirSync(outDir, { recursive: true });
  for (const f of readdirSync(outDir)) if (f.endsWith('.partial')) unlinkSync(join(outDir, f));
  // Resume: a pair is done when its output and its report both exist (the report is written last).
  const todo = mine.filter((p) => !(existsSync(p.job.out) && existsSync(p.job.report!)));
  const progress = new Progress(mine.length, mine.length - todo.length);
  const outcomes = await runPool(todo, Math.min(jobs, Math.max(todo.length, 1)), (o) => progress.done(o));
  progress.finish();

  // The summary covers every pair of this shard, finished now or before.
  const failed = new Map(outcomes.filter((o) => !o.ok).map((o) => [o.pair.job.out, o]));
  const rows = mine.map((p) => {
    const f = failed.get(p.job.out);
    if (f) return csvRow({ garment: p.garment, body: p.body, ok: false, ms: f.ms, error: f.error });
    const report = JSON.parse(readFileSync(p.job.report!, 'utf8')) as FitReport;
    return csvRow({ garment: p.garment, body: p.body, ok: true, ms: report.timings_ms.total ?? 0, report });
  });
  const csv = n === 1 ? 'summary.csv' : `summary.${k}-of-${n}.csv`;
  writeAtomic(join(outDir, csv), new TextEncoder().encode([CSV_COLUMNS.join(','), ...rows].join('\n') + '\n'));
  if (failed.size) throw new Error(`${failed.size} of ${mine.length} pairs failed (see ${join(outDir, csv)})`);
}

function runPool(pairs: Pair[], size: number, onDone: (o: Outcome) => void): Promise<Outcome[]> {
  if (!pairs.length) return Promise.resolve([]);
  return new Promise((resolve, reject) => {
    const outcomes: Outcome[] = [];
    let next = 0, running = 0;
    const workers: Worker[] = [];
    const feed = (w: Worker) => {
      if (next >= pairs.length) {
        void w.terminate();
        if (running === 0) resolve(outcomes);
        return;
      }
      const i = next++;
      running++;
      w.postMessage({ index: i, job: pairs[i].job });
    };
    for (let i = 0; i < size; i++) {
      const w = new Worker(new URL('./batch_worker.mjs', import.meta.url));
      workers.push(w);
      w.on('message', (m: { index: number; ok: boolean; ms: number; report?: FitReport; error?: string }) => {
        running--;
        const o: Outcome = { pair: pairs[m.index], ok: m.ok, ms: m.ms, report: m.report, error: m.error };
        outcomes.push(o);
        onDone(o);
        feed(w);
      });
      w.on('error', (e) => {
        for (const x of workers) void x.terminate();
        reject(e);
      });
      feed(w);
    }
  });
}

class Progress {
  private readonly tty = process.stderr.isTTY;
  private failed = 0;
  constructor(private readonly total: number, private count: number) {
    if (count) process.stderr.write(`garment-fit: ${count} of ${total} pairs already done, resuming\n`);
  }
  done(o: Outcome): void {
    this.count++;
    if (!o.ok) this.failed++;
    const width = 30, filled = Math.round((width * this.count) / this.total);
    const bar = `[${'#'.repeat(filled)}${'.'.repeat(width - filled)}] ${this.count}/${this.total}` +
      (this.failed ? `, ${this.failed} failed` : '');
    if (this.tty) process.stderr.write(`\r${bar} ${o.pair.garment} on ${o.pair.body}`.padEnd(100));
    else process.stderr.write(`${bar} ${o.pair.garment} on ${o.pair.body}: ${o.ok ? `${o.ms.toFixed(0)} ms` : o.error}\n`);
  }
  finish(): void {
    if (this.tty) process.stderr.write('\n');
  }
}
