// Which size fits: for each size of a garment fitted onto a body, the ease at the bust, waist
// and hips = the garment's girth there (its cloth's own length around the section, as a tape
// laid on the garment measures it, unstretched) - the body's girth there (convex hull, as in
// measure.ts); tight where the ease is below the size's design ease (or below 0), loose where it
// is far above; the recommended size is the smallest that is nowhere tight.
import type { BodyShape } from './model';
import type { LoadedBodyModel } from './make_body';
import { type GirthPlane, measureBody } from './measure';

export const SIZE_GIRTHS = ['bust', 'waist', 'hips'] as const;
export type SizeGirth = typeof SIZE_GIRTHS[number];

export interface SizeOptions {
  /** The ease each size is designed with, cm (default 0: tight only where the cloth is shorter than the body). */
  designEaseCm?: Partial<Record<SizeGirth, number>>;
  /**
   * A size chart: per size name, the body girths (cm) the size is made for; its design ease is
   * then the garment's girth - the chart's (overrides designEaseCm for that size).
   */
  chart?: Record<string, Partial<Record<SizeGirth, number>>>;
  /** Ease above the design ease from which a girth is called loose, cm (default 10). */
  looseCm?: number;
}

export interface SizeGirthRow {
  body_cm: number;
  garment_cm: number | null;
  ease_cm: number | null;
  design_ease_cm: number;
  flag: 'tight' | 'ok' | 'loose' | 'not covered';
}

export interface SizeRow {
  name: string;
  girths: Record<SizeGirth, SizeGirthRow>;
  tight: SizeGirth[];
  loose: SizeGirth[];
  /** the fit's metrics (docs/metrics.md), when the size was fitted. */
  metrics?: Record<string, number>;
}

export interface SizeTable {
  body: Record<SizeGirth, number>;
  sizes: SizeRow[];
  /** the recommended size's name, or null: no size fits. */
  recommended: string | null;
  /** one line: why this size, or why none. */
  reason: string;
}

/** The body's bust, waist and hip girths (cm) and their planes, on an hm08 body (the model's topology). */
export function bodyGirths(loaded: LoadedBodyModel, positions: Float64Array): { girths: Record<SizeGirth, number>; planes: Record<SizeGirth, GirthPlane> } {
  const { model, setup } = loaded;
  if (positions.length !== model.base.length) {
    throw new Error(`the body has ${positions.length / 3} vertices; sizes are measured on bodies of the MakeHuman hm08 mesh (${model.vertexCount}: a made body, the demo bodies), or give measurements`);
  }
  const shape: BodyShape = { positions, joints: new Float64Array(model.baseJoints.length) };
  const planes: Partial<Record<SizeGirth, GirthPlane>> = {};
  const m = measureBody(model, setup, shape, new Set(SIZE_GIRTHS), undefined, undefined, planes);
  return { girths: { bust: m.bust!, waist: m.waist!, hips: m.hips! }, planes: planes as Record<SizeGirth, GirthPlane> };
}

/**
 * The garment's girth at a plane (cm): the section of the fitted garment by the plane, each of
 * its segments measured on the garment as designed (the same points of the same triangles), the
 * longest closed run of segments. Null where the plane misses the garment or cuts it only in
 * runs that end on its border (the plane passes its top edge or a slit).
 */
export function garmentGirthAt(rest: Float64Array, fitted: Float64Array, indices: Uint32Array, plane: GirthPlane): number | null {
  const { point: p, normal: n } = plane;
  const nv = fitted.length / 3;
  const d = new Float64Array(nv);
  for (let i = 0; i < nv; i++) d[i] = (fitted[3 * i] - p[0]) * n[0] + (fitted[3 * i + 1] - p[1]) * n[1] + (fitted[3 * i + 2] - p[2]) * n[2];
  // union-find over crossed edges, keyed by their vertex pair
  const edgeId = new Map<number, number>();
  const parent: number[] = [];
  const find = (x: number): number => { while (parent[x] !== x) { parent[x] = parent[parent[x]]; x = parent[x]; } return x; };
  const id = (a: number, b: number) => {
    const key = a < b ? a * nv + b : b * nv + a;
    let e = edgeId.get(key);
    if (e === undefined) { e = parent.length; parent.push(e); edgeId.set(key, e); }
    return e;
  };
  const restPoint = (a: number, b: number): [number, number, number] => {
    const t = d[a] / (d[a] - d[b]);
    return [rest[3 * a] + t * (rest[3 * b] - rest[3 * a]), rest[3 * a + 1] + t * (rest[3 * b + 1] - rest[3 * a + 1]), rest[3 * a + 2] + t * (rest[3 * b + 2] - rest[3 * a + 2])];
  };
  const segments: { e: number; len: number }[] = [];
  const uses: number[] = [];
  for (let t = 0; t < indices.length; t += 3) {
    const v = [indices[t], indices[t + 1], indices[t + 2]];
    const crossed: [number, number][] = [];
    for (let k = 0; k < 3; k++) {
      const a = v[k], b = v[(k + 1) % 3];
      if ((d[a] > 0) !== (d[b] > 0)) crossed.push([a, b]);
    }
    if (crossed.length !== 2) continue;
    const [a1, b1] = crossed[0], [a2, b2] = crossed[1];
    const e1 = id(a1, b1), e2 = id(a2, b2);
    const P = restPoint(a1, b1), Q = restPoint(a2, b2);
    parent[find(e1)] = find(e2);
    uses[e1] = (uses[e1] ?? 0) + 1; uses[e2] = (uses[e2] ?? 0) + 1;
    segments.push({ e: e1, len: Math.hypot(P[0] - Q[0], P[1] - Q[1], P[2] - Q[2]) });
  }
  if (!segments.length) return null;
  // runs that end on the garment's border (an edge used once) are open: not a girth
  const open = new Set<number>();
  for (let e = 0; e < parent.length; e++) if (uses[e] !== 2) open.add(find(e));
  const total = new Map<number, number>();
  for (const s of segments) { const r = find(s.e); if (!open.has(r)) total.set(r, (total.get(r) ?? 0) + s.len); }
  if (!total.size) return null;
  return Math.max(...total.values()) * 100;
}

/** The size table and the recommendation from each size's garment girths at the body's planes. */
export function sizeTable(body: Record<SizeGirth, number>, sizes: { name: string; garment: Record<SizeGirth, number | null>; metrics?: Record<string, number> }[], options: SizeOptions = {}): SizeTable {
  const loose = options.looseCm ?? 10;
  const rows: SizeRow[] = sizes.map((s) => {
    const girths = {} as Record<SizeGirth, SizeGirthRow>;
    const tight: SizeGirth[] = [], looseList: SizeGirth[] = [];
    for (const g of SIZE_GIRTHS) {
      const garment = s.garment[g];
      const chart = options.chart?.[s.name]?.[g];
      const design = chart !== undefined && garment !== null ? garment - chart : options.designEaseCm?.[g] ?? 0;
      const ease = garment === null ? null : garment - body[g];
      let flag: SizeGirthRow['flag'] = 'not covered';
      if (ease !== null) {
        flag = ease < Math.max(0, design) - 1e-9 ? 'tight' : ease > design + loose ? 'loose' : 'ok';
        if (flag === 'tight') tight.push(g);
        if (flag === 'loose') looseList.push(g);
      }
      girths[g] = { body_cm: r1(body[g]), garment_cm: garment === null ? null : r1(garment), ease_cm: ease === null ? null : r1(ease), design_ease_cm: r1(design), flag };
    }
    return { name: s.name, girths, tight, loose: looseList, ...(s.metrics ? { metrics: s.metrics } : {}) };
  });
  // sizes from the smallest garment to the largest (sum of the girths they cover)
  const order = rows.map((r, i) => ({ r, i, sum: SIZE_GIRTHS.reduce((a, g) => a + (r.girths[g].garment_cm ?? 0), 0) }))
    .sort((a, b) => a.sum - b.sum || a.i - b.i).map((x) => x.r);
  const covered = (r: SizeRow) => SIZE_GIRTHS.some((g) => r.girths[g].flag !== 'not covered');
  const fits = order.filter((r) => covered(r) && r.tight.length === 0);
  const bodyCm = { bust: r1(body.bust), waist: r1(body.waist), hips: r1(body.hips) };
  if (!order.some(covered)) return { body: bodyCm, sizes: rows, recommended: null, reason: 'no size fits: no garment covers the bust, waist or hips of this body' };
  if (!fits.length) {
    const largest = order[order.length - 1];
    const worst = largest.tight.map((g) => ({ g, by: largest.girths[g].design_ease_cm - (largest.girths[g].ease_cm ?? 0) })).sort((a, b) => b.by - a.by)[0];
    return { body: bodyCm, sizes: rows, recommended: null, reason: `no size fits: even the largest size (${largest.name}) is tight at the ${worst.g} by ${worst.by.toFixed(1)} cm` };
  }
  const best = fits[0];
  const coveredGirths = SIZE_GIRTHS.filter((g) => best.girths[g].flag !== 'not covered');
  if (coveredGirths.every((g) => best.girths[g].flag === 'loose')) {
    const least = coveredGirths.map((g) => ({ g, by: (best.girths[g].ease_cm ?? 0) - best.girths[g].design_ease_cm })).sort((a, b) => a.by - b.by)[0];
    return { body: bodyCm, sizes: rows, recommended: null, reason: `no size fits: even the smallest size that is not tight (${best.name}) is loose everywhere, by ${least.by.toFixed(1)} cm or more (at the ${least.g})` };
  }
  const smaller = order.slice(0, order.indexOf(best)).filter(covered);
  const why = smaller.length ? `; ${smaller[smaller.length - 1].name} is tight at the ${smaller[smaller.length - 1].tight.join(' and ')}` : '';
  const looseNote = best.loose.length ? ` (loose at the ${best.loose.join(' and ')})` : '';
  return { body: bodyCm, sizes: rows, recommended: best.name, reason: `${best.name}: the smallest size that is nowhere tight${looseNote}${why}` };
}

const r1 = (v: number) => Math.round(v * 10) / 10;
