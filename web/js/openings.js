// The garment's openings (neck, arms, waist, legs) are its boundary loops: chains of edges that only one triangle
// uses. They are found from the geometry itself, so every GLB shows its real holes; labels come from the GLB's
// extras when the exporter wrote them.

/**
 * Boundary loops of an indexed triangle mesh.
 *
 * A GLB splits vertices along UV seams, which would make every seam look like a boundary, so vertices are first
 * welded by position (quantised to ``weldM`` metres).
 *
 * @param {Float32Array|number[]} positions [V*3] vertex positions, metres
 * @param {Uint32Array|Uint16Array|number[]|null} index [F*3] triangle corners (null: non-indexed triangles)
 * @param {number} weldM distance below which two vertices are one
 * @returns {{points: number[][], centroid: number[]}[]} each loop as ordered [x, y, z] points, largest first
 */
export function boundaryLoops(positions, index, weldM = 1e-6) {
  const vertexCount = positions.length / 3;
  const corners = index ?? Array.from({ length: vertexCount }, (_, i) => i);
  const weldOf = weldVertices(positions, weldM);

  // Each edge use filed under its lower vertex (a CSR list per vertex, a few entries each); within one vertex's
  // list an edge used once is boundary. Mesh-order memory access keeps this fast on 100k faces, where a Map of
  // edges is many times slower. The boundary edge keeps the direction of its use, so loops come out consistently
  // oriented.
  const faceCount = Math.floor(corners.length / 3);
  const rowStart = new Int32Array(vertexCount + 1);
  for (let f = 0; f < faceCount; f += 1) {
    for (let k = 0; k < 3; k += 1) {
      const a = weldOf[corners[f * 3 + k]];
      const b = weldOf[corners[f * 3 + ((k + 1) % 3)]];
      if (a !== b) rowStart[(a < b ? a : b) + 1] += 1;
    }
  }
  for (let v = 0; v < vertexCount; v += 1) rowStart[v + 1] += rowStart[v];
  const fill = rowStart.slice(0, vertexCount);
  const other = new Int32Array(rowStart[vertexCount]);
  const forward = new Uint8Array(rowStart[vertexCount]);
  for (let f = 0; f < faceCount; f += 1) {
    for (let k = 0; k < 3; k += 1) {
      const a = weldOf[corners[f * 3 + k]];
      const b = weldOf[corners[f * 3 + ((k + 1) % 3)]];
      if (a === b) continue;
      const lo = a < b ? a : b;
      const at = fill[lo];
      fill[lo] += 1;
      other[at] = a < b ? b : a;
      forward[at] = a < b ? 1 : 0;
    }
  }
  const next = new Map();
  for (let lo = 0; lo < vertexCount; lo += 1) {
    for (let i = rowStart[lo]; i < rowStart[lo + 1]; i += 1) {
      let uses = 0;
      for (let j = rowStart[lo]; j < rowStart[lo + 1]; j += 1) if (other[j] === other[i]) uses += 1;
      if (uses !== 1) continue;
      const [from, to] = forward[i] ? [lo, other[i]] : [other[i], lo];
      if (!next.has(from)) next.set(from, []);
      next.get(from).push(to);
    }
  }

  const loops = [];
  const usedEdge = new Set();
  const edgeId = (from, to) => from * vertexCount + to;
  for (const start of next.keys()) {
    for (const firstTo of next.get(start)) {
      if (usedEdge.has(edgeId(start, firstTo))) continue;
      const chain = [start];
      let from = start;
      let to = firstTo;
      // Walk until back at the start; a non-manifold vertex (two loops touching) offers several exits, any unused
      // one continues the walk.
      while (to !== undefined) {
        usedEdge.add(edgeId(from, to));
        if (to === start) break;
        chain.push(to);
        from = to;
        to = (next.get(from) ?? []).find((n) => !usedEdge.has(edgeId(from, n)));
      }
      if (chain.length >= 3) loops.push(chain);
    }
  }

  return loops
    .map((chain) => {
      const points = chain.map((v) => [positions[v * 3], positions[v * 3 + 1], positions[v * 3 + 2]]);
      return { points, centroid: meanPoint(points), length: loopLength(points) };
    })
    .sort((a, b) => b.length - a.length);
}

// log2 of a power-of-two table size at least twice ``count``, so open addressing stays short.
function tableBits(count) {
  let bits = 4;
  while (1 << bits < 2 * count) bits += 1;
  return bits;
}

// Representative (lowest original index) for every vertex, by position quantised to ``weldM`` cells, through an
// open-addressing table over the cells' integer coordinates.
function weldVertices(positions, weldM) {
  const vertexCount = positions.length / 3;
  const bits = tableBits(vertexCount);
  const mask = (1 << bits) - 1;
  const cellX = new Int32Array(mask + 1);
  const cellY = new Int32Array(mask + 1);
  const cellZ = new Int32Array(mask + 1);
  const owner = new Int32Array(mask + 1).fill(-1);
  const weldOf = new Int32Array(vertexCount);
  for (let v = 0; v < vertexCount; v += 1) {
    const qx = Math.round(positions[v * 3] / weldM);
    const qy = Math.round(positions[v * 3 + 1] / weldM);
    const qz = Math.round(positions[v * 3 + 2] / weldM);
    const hash = Math.imul(Math.imul(qx, 0x9e3779b1) ^ Math.imul(qy, 0x85ebca77) ^ qz, 0xc2b2ae3d);
    let slot = hash >>> (32 - bits);
    while (owner[slot] !== -1 && (cellX[slot] !== qx || cellY[slot] !== qy || cellZ[slot] !== qz)) {
      slot = (slot + 1) & mask;
    }
    if (owner[slot] === -1) {
      owner[slot] = v;
      cellX[slot] = qx;
      cellY[slot] = qy;
      cellZ[slot] = qz;
    }
    weldOf[v] = owner[slot];
  }
  return weldOf;
}

function meanPoint(points) {
  const sum = [0, 0, 0];
  for (const p of points) for (let i = 0; i < 3; i += 1) sum[i] += p[i];
  return sum.map((s) => s / points.length);
}

function loopLength(points) {
  let total = 0;
  for (let i = 0; i < points.length; i += 1) {
    const a = points[i];
    const b = points[(i + 1) % points.length];
    total += Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  }
  return total;
}

/**
 * Name each loop from the exporter's labelled openings: the label whose centre is nearest the loop's centroid.
 * ``labelled``: [{label, center: [x, y, z]}]; loops with no labelled opening within ``maxDistM`` keep "opening N".
 */
export function labelLoops(loops, labelled, maxDistM = 0.15) {
  const free = [...labelled];
  return loops.map((loop, i) => {
    let best = -1;
    let bestDist = maxDistM;
    free.forEach((candidate, j) => {
      const c = candidate.center;
      const d = Math.hypot(c[0] - loop.centroid[0], c[1] - loop.centroid[1], c[2] - loop.centroid[2]);
      if (d < bestDist) {
        bestDist = d;
        best = j;
      }
    });
    const label = best >= 0 ? free.splice(best, 1)[0].label : `opening ${i + 1}`;
    return { ...loop, label };
  });
}

/**
 * Labelled opening centres from glTF extras, tolerant of the shapes an exporter may choose:
 * ``{openings: {neck: {center: [..]}}}``, ``{openings: [{label, center}]}`` or ``{openings: {neck: [[x,y,z], ...]}}``.
 */
export function openingsFromExtras(extras) {
  const raw = extras?.openings;
  if (!raw) return [];
  const entries = Array.isArray(raw)
    ? raw.map((o, i) => [o.label ?? o.name ?? `opening ${i + 1}`, o])
    : Object.entries(raw);
  const result = [];
  for (const [label, value] of entries) {
    const center = centreOf(value);
    if (center) result.push({ label, center });
  }
  return result;
}

function centreOf(value) {
  const isPoint = (p) => Array.isArray(p) && p.length === 3 && p.every(Number.isFinite);
  if (isPoint(value)) return value;
  if (value && isPoint(value.center)) return value.center;
  if (value && isPoint(value.centre)) return value.centre;
  const points = Array.isArray(value) ? value : value?.points ?? value?.loop;
  if (Array.isArray(points) && points.length && points.every(isPoint)) return meanPoint(points);
  return null;
}
