#!/usr/bin/env node
// Render three.js's shadow maps of a `hybrid export` folder as shadow-visibility buffers hybrid compare reads.
//
//   node render.mjs --export EXPORT_DIR --out BUFFER_DIR [--buffers basic:512,pcf:2048,...] [--format npy|png]
//                   [--camera auto|glb|json] [--lights auto|glb|json] [--bias TYPE:NORMAL:DEPTH,...]
//                   [--side glb|front|double] [--mistake fromarray-camera|fromarray-light|no-flip]
//                   [--chromium /usr/bin/chromium]
//
// Starts the system Chromium headless with WebGL2 on SwiftShader (no GPU needed), serves page/,
// node_modules/three and the export folder from a server on 127.0.0.1 only, and writes one buffer
// per light and {type, size}: BUFFER_DIR/<light>-<type>-<size>.npy (float32, (H, W), row 0 at the
// top, 1 lit / 0 shadowed) or a 16-bit grey PNG, and BUFFER_DIR/render.json (GL renderer, three.js
// revision, which camera, lights and shadow frusta were used, each buffer's biases and time).

import { createServer } from "node:http";
import { readFile, writeFile, mkdir } from "node:fs/promises";
import { existsSync } from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";
import zlib from "node:zlib";
import puppeteer from "puppeteer-core";

const here = path.dirname(fileURLToPath(import.meta.url));

// WebGL2 in headless Chromium without a GPU: ANGLE on SwiftShader (Vulkan). Newer Chromium refuses
// the SwiftShader fallback for WebGL unless it is asked for with --enable-unsafe-swiftshader.
export const CHROMIUM_FLAGS = [
  "--use-angle=swiftshader",
  "--enable-unsafe-swiftshader",
  "--ignore-gpu-blocklist",
  "--no-sandbox", // CI containers run as root, where Chromium's sandbox cannot start
  "--disable-dev-shm-usage", // small /dev/shm in containers
  "--no-first-run",
  "--no-default-browser-check",
];

// Wrong on purpose (--mistake), to see what hybrid compare says: the camera's or the light's matrices
// read with Matrix4.fromArray (column-major: hybrid's rows become columns), rows left bottom-up.
const MISTAKES = ["none", "fromarray-camera", "fromarray-light", "no-flip"];

function parseArgs(argv) {
  const options = { buffers: "basic:512,basic:2048,pcf:512,pcf:2048,vsm:512,vsm:2048", format: "npy", camera: "auto", lights: "auto",
    chromium: process.env.CHROMIUM || "/usr/bin/chromium", timeout: 170, bias: "", side: "glb", mistake: "none" };
  for (let i = 0; i < argv.length; i++) {
    const key = argv[i].replace(/^--/, "");
    if (!(key in options) && key !== "export" && key !== "out") usage(`unknown option ${argv[i]}`);
    if (i + 1 >= argv.length) usage(`${argv[i]} needs a value`);
    options[key] = argv[++i];
  }
  if (!options.export || !options.out) usage("--export and --out are required");
  const buffers = options.buffers.split(",").map((item) => {
    const [type, size] = item.split(":");
    if (!["basic", "pcf", "vsm"].includes(type) || !/^\d+$/.test(size ?? "")) usage(`--buffers ${item}: expected TYPE:SIZE, TYPE basic|pcf|vsm`);
    return { type, size: Number(size) };
  });
  if (!["npy", "png"].includes(options.format)) usage("--format npy|png");
  const bias = {};
  for (const item of options.bias ? options.bias.split(",") : []) {
    const [type, normal, depth] = item.split(":");
    if (!["basic", "pcf", "vsm"].includes(type) || !(Number.isFinite(Number(normal)) && Number.isFinite(Number(depth)))) usage(`--bias ${item}: expected TYPE:NORMAL:DEPTH in texels`);
    bias[type] = { normal: Number(normal), depth: Number(depth) };
  }
  if (!["glb", "front", "double"].includes(options.side)) usage("--side glb|front|double");
  if (!MISTAKES.includes(options.mistake)) usage(`--mistake ${MISTAKES.join("|")}`);
  for (const key of ["camera", "lights"]) if (!["auto", "glb", "json"].includes(options[key])) usage(`--${key} auto|glb|json`);
  return { ...options, buffers, bias, timeout: Number(options.timeout) };
}

function usage(message) {
  console.error(`render.mjs: ${message}\nusage: node render.mjs --export DIR --out DIR [--buffers basic:512,pcf:2048,...] [--format npy|png] [--camera auto|glb|json] [--lights auto|glb|json] [--bias TYPE:NORMAL:DEPTH,...] [--side glb|front|double] [--mistake ${MISTAKES.join("|")}] [--chromium PATH]`);
  process.exit(2);
}

const MIME = { ".html": "text/html", ".mjs": "text/javascript", ".js": "text/javascript", ".json": "application/json", ".glb": "model/gltf-binary" };

/** A static server on 127.0.0.1 (an ephemeral port): the page, three.js, and the export folder, nothing else. */
async function serve(exportDir) {
  const roots = { "/three/": path.join(here, "node_modules", "three"), "/export/": path.resolve(exportDir), "/": path.join(here, "page") };
  const server = createServer(async (request, response) => {
    const url = new URL(request.url, "http://127.0.0.1");
    const pathname = url.pathname === "/" ? "/index.html" : decodeURIComponent(url.pathname);
    const prefix = Object.keys(roots).find((p) => pathname.startsWith(p));
    const file = path.resolve(roots[prefix], "." + pathname.slice(prefix.length - 1));
    if (!file.startsWith(roots[prefix] + path.sep)) { response.writeHead(403).end(); return; }
    try {
      const body = await readFile(file);
      response.writeHead(200, { "content-type": MIME[path.extname(file)] ?? "application/octet-stream", "cache-control": "no-store" }).end(body);
    } catch {
      response.writeHead(404).end();
    }
  });
  await new Promise((resolve) => server.listen(0, "127.0.0.1", resolve));
  return server;
}

/** A .npy (format 1.0) of float32 (H, W), C order. */
export function npy(values, height, width) {
  let header = `{'descr': '<f4', 'fortran_order': False, 'shape': (${height}, ${width}), }`;
  header += " ".repeat(63 - ((10 + header.length) % 64)) + "\n"; // the header ends on a 64-byte boundary
  const prefix = Buffer.alloc(10);
  Buffer.from("\x93NUMPY", "latin1").copy(prefix);
  prefix[6] = 1; prefix[7] = 0;
  prefix.writeUInt16LE(header.length, 8);
  return Buffer.concat([prefix, Buffer.from(header, "latin1"), Buffer.from(values.buffer, values.byteOffset, values.byteLength)]);
}

/** A 16-bit grey PNG of values in [0, 1] (hybrid divides by 65535). */
export function png16(values, height, width) {
  const raw = Buffer.alloc(height * (1 + 2 * width));
  for (let y = 0; y < height; y++) {
    const row = y * (1 + 2 * width); // filter byte 0, then big-endian samples
    for (let x = 0; x < width; x++) raw.writeUInt16BE(Math.round(Math.min(Math.max(values[y * width + x], 0), 1) * 65535), row + 1 + 2 * x);
  }
  const chunk = (type, data) => {
    const length = Buffer.alloc(4); length.writeUInt32BE(data.length);
    const body = Buffer.concat([Buffer.from(type, "latin1"), data]);
    const crc = Buffer.alloc(4); crc.writeUInt32BE(zlib.crc32(body) >>> 0);
    return Buffer.concat([length, body, crc]);
  };
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0); ihdr.writeUInt32BE(height, 4);
  ihdr[8] = 16; ihdr[9] = 0; // 16 bits, grey
  return Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), chunk("IHDR", ihdr),
    chunk("IDAT", zlib.deflateSync(raw, { level: 9 })), chunk("IEND", Buffer.alloc(0))]);
}

async function main() {
  const options = parseArgs(process.argv.slice(2));
  for (const name of ["camera.json", "scene.glb"]) {
    if (!existsSync(path.join(options.export, name))) { console.error(`render.mjs: ${options.export} has no ${name} (run hybrid export first)`); process.exit(2); }
  }
  if (!existsSync(options.chromium)) { console.error(`render.mjs: no Chromium at ${options.chromium} (--chromium PATH or CHROMIUM=...)`); process.exit(2); }
  const started = Date.now();
  const server = await serve(options.export);
  const browser = await puppeteer.launch({ executablePath: options.chromium, headless: true, args: CHROMIUM_FLAGS, protocolTimeout: options.timeout * 1000 });
  let result;
  try {
    const page = await browser.newPage();
    const errors = [];
    page.on("console", (m) => {
      if (["error", "warn"].includes(m.type()) && !m.text().includes("GL Driver Message (OpenGL, Performance")) console.error(`page ${m.type()}: ${m.text()}`);
    });
    page.on("pageerror", (e) => errors.push(e.message));
    await page.goto(`http://127.0.0.1:${server.address().port}/`, { waitUntil: "load" });
    await page.waitForFunction("window.pageReady === true || window.onerror", { timeout: 30000 }).catch(() => {
      throw new Error(`the page did not load: ${errors.join("; ") || "no error reported"}`);
    });
    const hasWebGL2 = await page.evaluate(() => !!document.createElement("canvas").getContext("webgl2"));
    if (!hasWebGL2) throw new Error(`no WebGL2 context in headless Chromium (flags: ${CHROMIUM_FLAGS.join(" ")})`);
    result = await page.evaluate((config) => window.renderVisibility(config), { buffers: options.buffers, camera: options.camera, lights: options.lights, bias: options.bias, side: options.side, mistake: options.mistake });
    if (errors.length) throw new Error(errors.join("; "));
  } finally {
    await browser.close();
    server.close();
  }
  await mkdir(options.out, { recursive: true });
  const written = [];
  for (const buffer of result.buffers) {
    const bytes = Buffer.from(buffer.data, "base64");
    const values = new Float32Array(bytes.buffer, bytes.byteOffset, bytes.byteLength / 4);
    const file = path.join(options.out, `${buffer.light}-${buffer.type}-${buffer.size}.${options.format}`);
    await writeFile(file, options.format === "npy" ? npy(values, result.height, result.width) : png16(values, result.height, result.width));
    written.push(file);
    delete buffer.data;
    buffer.file = path.basename(file);
  }
  const record = { ...result, chromium_flags: CHROMIUM_FLAGS, seconds: (Date.now() - started) / 1000 };
  await writeFile(path.join(options.out, "render.json"), JSON.stringify(record, null, 2) + "\n");
  console.error(`render.mjs: ${result.glRenderer}, three.js r${result.three}`);
  for (const note of result.notes) console.error(`render.mjs: ${note}`);
  console.error(`render.mjs: ${written.length} buffers into ${options.out} in ${record.seconds.toFixed(1)} s`);
}

main().catch((error) => {
  console.error(`render.mjs: ${error.message}`);
  process.exit(1);
});
