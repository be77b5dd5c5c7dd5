// Run one job in the real MicroPython VM (npm @micropython/micropython-webassembly-pyscript).
//
// Usage: node tools/mpvm/run.mjs JOB.json
// JOB.json: {
//   "heapsize": bytes of MicroPython heap (default 1 MiB, like a small board),
//   "mounts":   [[vm_dir, host_dir], ...]   copied recursively (*.py and *.json only),
//   "inputs":   [[vm_path, host_path], ...] single files copied in,
//   "code":     Python source run as the VM's __main__,
//   "outputs":  [[vm_path, host_path], ...] files copied out after the run
//   "repeat":   {"code": "...", "times": N}  optional: after "code", run this N more times,
//               each in its own runPython call (globals persist). gc.collect() frees garbage
//               only at the start of a call in this port (inside one call it frees nothing),
//               so a long run split this way keeps its heap, and can measure it.
// }
// stdout of the VM goes to stdout. Exit code 0 when the code ran to the end, 1 when it
// raised (the traceback goes to stderr), 2 for a bad job.
import { loadMicroPython } from "@micropython/micropython-webassembly-pyscript";
import fs from "node:fs";
import path from "node:path";

function die(msg) {
  process.stderr.write("mpvm: " + msg + "\n");
  process.exit(2);
}

const jobPath = process.argv[2];
if (!jobPath) die("usage: node run.mjs JOB.json");
let job;
try {
  job = JSON.parse(fs.readFileSync(jobPath, "utf8"));
} catch (e) {
  die("cannot read job " + jobPath + ": " + e.message);
}

const mp = await loadMicroPython({
  heapsize: job.heapsize || 1024 * 1024,
  pystack: job.pystack || 8192,
  stdout: (d) => process.stdout.write(d),
  stderr: (d) => process.stderr.write(d),
  linebuffer: false,
});

function mkdirs(vmDir) {
  let cur = "";
  for (const part of vmDir.split("/").filter((p) => p)) {
    cur += "/" + part;
    try {
      mp.FS.mkdir(cur);
    } catch (e) {
      // exists
    }
  }
}

function copyTree(vmDir, hostDir) {
  mkdirs(vmDir);
  for (const ent of fs.readdirSync(hostDir, { withFileTypes: true })) {
    if (ent.name.startsWith(".") || ent.name === "__pycache__") continue;
    const h = path.join(hostDir, ent.name);
    const v = vmDir + "/" + ent.name;
    if (ent.isDirectory()) copyTree(v, h);
    else if (/\.(py|json)$/.test(ent.name)) mp.FS.writeFile(v, fs.readFileSync(h));
  }
}

for (const [vmDir, hostDir] of job.mounts || []) copyTree(vmDir, hostDir);
for (const [vmPath, hostPath] of job.inputs || []) {
  mkdirs(path.posix.dirname(vmPath));
  mp.FS.writeFile(vmPath, fs.readFileSync(hostPath));
}

let rc = 0;
try {
  mp.runPython(job.code || "");
  const rep = job.repeat;
  for (let i = 0; rep && i < rep.times; i++) mp.runPython(rep.code);
} catch (e) {
  process.stderr.write(String(e.message || e) + "\n");
  rc = 1;
}
for (const [vmPath, hostPath] of job.outputs || []) {
  try {
    fs.writeFileSync(hostPath, mp.FS.readFile(vmPath));
  } catch (e) {
    process.stderr.write("mpvm: output " + vmPath + " missing\n");
    rc = rc || 1;
  }
}
process.exit(rc);
