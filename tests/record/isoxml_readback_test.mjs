// Reads spray-record's ISOXML export back with an independent reader (npm isoxml, dev4Agriculture)
// and checks its area, volume and record count against the GeoPackage (read through GDAL's ogrinfo)
// within 0.1 %.
// Usage: node isoxml_readback_test.mjs --tool SPRAY_RECORD --job JOB.toml --npm-dir DIR --out DIR
import { execFileSync } from 'node:child_process';
import { mkdirSync, readFileSync, readdirSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { join } from 'node:path';

const args = Object.fromEntries(process.argv.slice(2).reduce((a, v, i, all) =>
  (v.startsWith('--') ? [...a, [v.slice(2), all[i + 1]]] : a), []));
const require = createRequire(join(args['npm-dir'], 'node_modules', 'x.js'));
const { ISOXMLManager } = require('isoxml');
const JSZip = require('jszip');

rmSync(args.out, { recursive: true, force: true });
mkdirSync(args.out, { recursive: true });
const gpkg = join(args.out, 'job.gpkg');
execFileSync(args.tool, ['run', '--job', args.job, '--gpkg', gpkg, '--sections', '16', '--duration', '300',
  '--speedup', '0'], { stdio: 'ignore' });
const exp = execFileSync(args.tool, ['export-isoxml', '--job', args.job, '--gpkg', gpkg, '--out', args.out]).toString();
console.log(exp.trim());

// The GeoPackage's own totals, through GDAL.
const sql = execFileSync('ogrinfo', ['-ro', '-q', gpkg, '-sql',
  'SELECT COUNT(*) AS n, SUM(area_m2) AS area, SUM(volume_l) AS vol FROM as_applied']).toString();
const field = (name) => Number(new RegExp(`${name} \\(\\w+\\) = ([0-9.eE+-]+)`).exec(sql)[1]);
const gp = { records: field('n'), area_m2: field('area'), volume_l: field('vol') };

const zip = new JSZip();
const dir = join(args.out, 'TASKDATA');
for (const f of readdirSync(dir)) zip.file(`TASKDATA/${f}`, readFileSync(join(dir, f)));
const data = await zip.generateAsync({ type: 'uint8array' });
const m = new ISOXMLManager();
await m.parseISOXMLFile(data, 'application/zip');
const warnings = m.getWarnings();
const task = m.rootElement.attributes.Task[0];
const tlg = task.attributes.TimeLog[0];
const info = tlg.parseBinaryFile();
if (tlg.parsingErrors.length) throw new Error(tlg.parsingErrors.join('; '));

// Per section element: area = width × Δ(effective distance), volume = area × actual rate.
const last = {};
let area = 0, volume = 0, records = 0;
for (const r of info.timeLogs) {
  records++;
  const keys = Object.keys(r.values);
  const det = keys[0].split('_')[1];
  const width = r.values[`0043_${det}`] / 1000;           // DDI 0x43 mm → m
  const dist = r.values[`0075_${det}`] / 1000;           // DDI 0x75 mm → m (cumulative)
  const rate = r.values[`0002_${det}`] * 0.01 / 100;       // DDI 0x02 0.01 mm³/m² → L/ha
  const a = width * (dist - (last[det] ?? 0));
  last[det] = dist;
  area += a;
  volume += a * 1e-4 * rate;
  if (!r.isValidPosition) throw new Error(`record ${records} has no position`);
}
const rel = (x, y) => Math.abs(x - y) / Math.max(Math.abs(y), 1e-12);
const rows = [
  ['records', records, gp.records, rel(records, gp.records)],
  ['area_m2', area, gp.area_m2, rel(area, gp.area_m2)],
  ['volume_l', volume, gp.volume_l, rel(volume, gp.volume_l)],
];
console.log('figure      isoxml          geopackage      rel_diff');
for (const [n, a, b, d] of rows) console.log(`${n.padEnd(11)} ${a.toFixed(3).padEnd(15)} ${b.toFixed(3).padEnd(15)} ${(d * 100).toFixed(4)} %`);
const bad = rows.filter(([, , , d]) => !(d <= 0.001));  // NaN fails too
if (warnings.length) console.log(`isoxml warnings (${warnings.length}): ${warnings.slice(0, 5).join(' | ')}`);
if (bad.length) {
  console.log(`FAIL: ${bad.map(r => r[0]).join(', ')} differ by more than 0.1 %`);
  console.log('0 passed, 1 failed');
  process.exit(1);
}
console.log('1 passed, 0 failed');
