// Writes assets/meshes/bunny.obj from the npm package "bunny" 1.0.1 (the Stanford bunny,
// Public Domain), keeping its coordinates and triangles exactly as the package has them.
//
//   node assets/tools/bunny_from_npm.mjs [PACKAGE_DIR] [OUT]
//
// PACKAGE_DIR is the installed package (the folder holding its package.json), by default
// found through Node's module resolution; OUT defaults to assets/meshes/bunny.obj next to
// this script. regenerate.sh installs the package into a temporary folder and passes it.
import { createRequire } from "node:module";
import { readFileSync, writeFileSync, mkdirSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const packageDir = process.argv[2] ? resolve(process.argv[2]) : null;
const outPath = resolve(process.argv[3] ?? join(here, "..", "meshes", "bunny.obj"));

const require = createRequire(packageDir ? join(packageDir, "index.js") : import.meta.url);
const entry = packageDir ? packageDir : "bunny";
const pkgJson = JSON.parse(readFileSync(join(packageDir ?? dirname(require.resolve("bunny")), "package.json"), "utf8"));
if (pkgJson.name !== "bunny" || pkgJson.version !== "1.0.1") {
  throw new Error(`expected the npm package bunny@1.0.1, found ${pkgJson.name}@${pkgJson.version}`);
}
const { positions, cells } = require(entry);

// ---- check what we were given -----------------------------------------------------------
if (!Array.isArray(positions) || !Array.isArray(cells)) throw new Error("package lacks positions/cells arrays");
positions.forEach((p, i) => {
  if (p.length !== 3 || !p.every(Number.isFinite)) throw new Error(`position ${i} is not 3 finite numbers`);
});
cells.forEach((c, i) => {
  if (c.length !== 3) throw new Error(`cell ${i} is not a triangle`);
  if (!c.every((k) => Number.isInteger(k) && k >= 0 && k < positions.length)) throw new Error(`cell ${i} index out of range`);
});

const lo = [Infinity, Infinity, Infinity];
const hi = [-Infinity, -Infinity, -Infinity];
for (const p of positions) {
  for (let a = 0; a < 3; ++a) {
    lo[a] = Math.min(lo[a], p[a]);
    hi[a] = Math.max(hi[a], p[a]);
  }
}

// Signed volume (divergence theorem), about the box centre: positive when the triangles are
// counter-clockwise seen from outside.
const signedVolume = (tris) => {
  const o = [0, 1, 2].map((a) => 0.5 * (lo[a] + hi[a]));
  let six = 0;
  for (const [i, j, k] of tris) {
    const a = positions[i].map((v, d) => v - o[d]);
    const b = positions[j].map((v, d) => v - o[d]);
    const c = positions[k].map((v, d) => v - o[d]);
    six += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  return six / 6;
};

let triangles = cells.map((c) => [c[0], c[1], c[2]]);
let volume = signedVolume(triangles);
let orientationNote = "triangles in the package's own order and winding, which is already outward (positive volume)";
if (volume < 0) {
  triangles = triangles.map(([a, b, c]) => [a, c, b]);
  volume = -volume;
  orientationNote = "winding FLIPPED (each cell a,b,c written as a,c,b): the package's cells enclose a negative volume";
}

const used = new Set(triangles.flat());
const fmt = (v) => String(v); // JavaScript's shortest round-trip form: the package's digits unchanged

const header = [
  "Stanford bunny, from the npm package \"bunny\" 1.0.1 (https://www.npmjs.com/package/bunny,",
  "git://github.com/mikolalysenko/bunny.git, license: Public Domain). The model is part of the",
  "Stanford 3D Scanning Repository (http://graphics.stanford.edu/data/3Dscanrep/).",
  "Written by assets/tools/bunny_from_npm.mjs; regenerate with assets/tools/regenerate.sh.",
  `Package arrays: positions.length = ${positions.length}, cells.length = ${cells.length} (${used.size} vertices referenced).`,
  "Coordinates are the package's own, unchanged and unscaled (its units, not metres; scenes scale it).",
  `Bounding box: min (${lo.map(fmt).join(", ")}), max (${hi.map(fmt).join(", ")}),`,
  `  size (${hi.map((h, a) => +(h - lo[a]).toPrecision(12)).join(", ")}).`,
  `Orientation: ${orientationNote}.`,
  `Enclosed volume: ${volume.toPrecision(10)} (package units cubed).`,
];

let text = header.map((l) => `# ${l}\n`).join("");
text += `# ${positions.length} vertices, ${triangles.length} triangles\n`;
for (const p of positions) text += `v ${fmt(p[0])} ${fmt(p[1])} ${fmt(p[2])}\n`;
for (const [a, b, c] of triangles) text += `f ${a + 1} ${b + 1} ${c + 1}\n`;

mkdirSync(dirname(outPath), { recursive: true });
writeFileSync(outPath, text);
console.log(`${outPath}: ${positions.length} vertices, ${triangles.length} triangles, volume ${volume.toPrecision(10)}`);
