// Global alignment (paper §4) through the real WASM core: a sleeve follows an arm bent at the
// elbow; a torso garment follows a moved skeleton.
import { beforeAll, describe, expect, it } from 'vitest';
import type { GarmentFitCore } from '../../web/src/core/core';
import { loadCoreNode } from '../../web/src/core/node';
import { armBody, armPoint, armSkeleton, dot, edges, len, sleeve, sub, vertex, type Vec3 } from './fixtures';

let core: GarmentFitCore;
beforeAll(async () => {
  core = await loadCoreNode();
});

// Distance from p to the bent arm's axis, and the arm-length coordinate of its nearest point.
function toArmAxis(p: Vec3, elbowDeg: number): { distance: number; s: number } {
  let best = { distance: Infinity, s: 0 };
  for (let s = 0; s <= 0.7; s += 0.0005) {
    const d = len(sub(p, armPoint(elbowDeg, s)));
    if (d < best.distance) best = { distance: d, s };
  }
  return best;
}

describe('global alignment', () => {
  it('makes a sleeve follow an arm bent 90 degrees at the elbow', () => {
    const garment = sleeve();
    const session = core.createSession();
    session.setBody(armBody(90));
    session.setBodySkeleton(armSkeleton(90));
    session.setGarment(garment);
    session.setGarmentSkeleton(armSkeleton(0).heads, armSkeleton(0).tails);
    session.run('align');
    const fitted = session.result();
    const report = session.report();
    expect(report.counts.inverted_tets).toBe(0);
    expect(report.counts.tets).toBeGreaterThan(0);

    // Every sleeve vertex stays about one sleeve radius (5.5 cm) from the bent axis; the inside
    // of the bend is compressed to about 2.5 cm, into the arm (4 cm): adjustment clears it.
    const n = fitted.length / 3;
    let farEnd = 0;
    for (let i = 0; i < n; i++) {
      const rest = vertex(garment, i);
      const { distance, s } = toArmAxis(vertex(fitted, i), 90);
      expect(distance).toBeGreaterThan(0.02);
      expect(distance).toBeLessThan(0.075);
      // Vertices of the forearm part (rest x > 0.4) end up along the forearm.
      if (rest[0] > 0.4) {
        expect(s).toBeGreaterThan(0.33);
        farEnd++;
      }
    }
    expect(farEnd).toBeGreaterThan(50);

    // Little strain away from the elbow: on the outer halves of the upper arm and forearm (the
    // bend is spread over the inner halves, so the inside of the elbow does not fold).
    const strains: number[] = [];
    for (const [a, b] of edges(garment.indices)) {
      const ra = vertex(garment, a), rb = vertex(garment, b);
      if (Math.abs(ra[0] - 0.3) < 0.15 || Math.abs(rb[0] - 0.3) < 0.15) continue;
      const l0 = len(sub(ra, rb)), l1 = len(sub(vertex(fitted, a), vertex(fitted, b)));
      strains.push(Math.abs(l1 / l0 - 1));
    }
    strains.sort((x, y) => x - y);
    expect(strains[Math.floor(0.95 * strains.length)]).toBeLessThan(0.08);
    session.dispose();
  });

  it('takes the automatic skeleton of a posed body in its rest pose', () => {
    // The body's skeleton says its forearm turned 90 degrees about +Z from rest: the automatic
    // skeleton straightens it, as the straight sleeve was made, and the sleeve then follows.
    const posed = armSkeleton(90);
    const turn = [0, 0, Math.SQRT1_2, Math.SQRT1_2];
    posed.rotations = Float64Array.from([0, 0, 0, 1, ...turn, ...turn]);
    const garment = sleeve();
    const session = core.createSession();
    session.setBody(armBody(90));
    session.setBodySkeleton(posed);
    session.setGarment(garment);
    const auto = session.autoGarmentSkeleton();
    const forearm = sub([auto.tails[3], auto.tails[4], auto.tails[5]], [auto.heads[3], auto.heads[4], auto.heads[5]]);
    expect(dot(forearm, [1, 0, 0]) / len(forearm)).toBeGreaterThan(0.95);
    session.run('align');
    const fitted = session.result();
    let along = 0, forearmVertices = 0;
    for (let i = 0; i < fitted.length / 3; i++) {
      if (vertex(garment, i)[0] <= 0.4) continue;
      forearmVertices++;
      if (toArmAxis(vertex(fitted, i), 90).s > 0.33) along++;
    }
    expect(along).toBe(forearmVertices);
    session.dispose();
  });

  it("turns a sleeve about the arm as the body's rig twists the forearm", () => {
    // Joint positions cannot show a bone turning about itself; the rig's rotations can. The
    // forearm and wrist turn 16 degrees about the arm's axis, so the sleeve's forearm part
    // turns with them, and stays put when the skeleton carries no rotations.
    const garment = sleeve();
    const half = (16 / 2) * (Math.PI / 180);
    const twist = [Math.sin(half), 0, 0, Math.cos(half)];
    const turnAt = (rotations?: Float64Array) => {
      const body = armSkeleton(0);
      if (rotations) body.rotations = rotations;
      const session = core.createSession();
      session.setBody(armBody(0));
      session.setBodySkeleton(body);
      session.setGarment(garment);
      session.setGarmentSkeleton(armSkeleton(0).heads, armSkeleton(0).tails);
      session.run('align');
      const fitted = session.result();
      session.dispose();
      const turns: number[] = [];
      for (let i = 0; i < fitted.length / 3; i++) {
        const [x, y, z] = vertex(garment, i);
        if (x < 0.47) continue;
        const [, fy, fz] = vertex(fitted, i);
        const d = Math.atan2(fz, fy) - Math.atan2(z, y);
        turns.push((Math.atan2(Math.sin(d), Math.cos(d)) * 180) / Math.PI);
      }
      return turns;
    };
    const twisted = turnAt(Float64Array.from([0, 0, 0, 1, ...twist, ...twist]));
    expect(twisted.length).toBeGreaterThan(50);
    for (const t of twisted) expect(Math.abs(t - 16)).toBeLessThan(4);
    for (const t of turnAt()) expect(Math.abs(t)).toBeLessThan(2);
  });

  it('leaves a garment in place when the skeletons agree', () => {
    const garment = sleeve();
    const session = core.createSession();
    session.setBody(armBody(0));
    session.setBodySkeleton(armSkeleton(0));
    session.setGarment(garment);
    session.run('align');
    const fitted = session.result();
    let maxMove = 0;
    for (let i = 0; i < fitted.length; i++) maxMove = Math.max(maxMove, Math.abs(fitted[i] - garment.positions[i]));
    expect(maxMove).toBeLessThan(0.002);
    session.dispose();
  });

  it('centres the cuff of a sleeve on the wrist of an arm bent 45 degrees', () => {
    const garment = sleeve();
    const session = core.createSession();
    session.setBody(armBody(45));
    session.setBodySkeleton(armSkeleton(45));
    session.setGarment(garment);
    session.setGarmentSkeleton(armSkeleton(0).heads, armSkeleton(0).tails);
    session.run('align');
    const at45 = session.result();
    const wrist45 = armPoint(45, 0.55);
    // The sleeve's end ring is centred on the bent wrist.
    const end: Vec3 = [0, 0, 0];
    let count = 0;
    for (let i = 0; i < at45.length / 3; i++)
      if (vertex(garment, i)[0] > 0.549) {
        const p = vertex(at45, i);
        end[0] += p[0], end[1] += p[1], end[2] += p[2], count++;
      }
    const centre: Vec3 = [end[0] / count, end[1] / count, end[2] / count];
    expect(len(sub(centre, wrist45))).toBeLessThan(0.02);
    expect(dot(sub(centre, armPoint(45, 0.3)), [Math.cos(Math.PI / 4), Math.sin(Math.PI / 4), 0])).toBeGreaterThan(0.2);
    session.dispose();
  });
});
