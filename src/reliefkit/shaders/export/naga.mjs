// naga (wgpu's shader translator, the npm package naga-wasm) for reliefkit's WGSL export.
//   node naga.mjs NAGA_ENTRY glsl-to-wgsl   < shader.frag > shader.wgsl
//   node naga.mjs NAGA_ENTRY validate-wgsl  < shader.wgsl
//   node naga.mjs NAGA_ENTRY version
// NAGA_ENTRY is the path of naga-wasm's dist/node.js. glsl-to-wgsl parses Vulkan GLSL 4.50
// (a fragment shader), validates the module and writes WGSL; validate-wgsl parses WGSL with
// naga's WGSL front end and runs its validator (types, uniformity, bindings), as wgpu does
// before it accepts a shader module. Errors go to stderr as naga formats them; exit code 1.
import { readFileSync } from "node:fs";
import { pathToFileURL } from "node:url";

const [entry, command] = process.argv.slice(2);
const naga = await import(pathToFileURL(entry).href);

function fail(error) {
  process.stderr.write(`error: ${error.formatted ?? error.message ?? String(error)}\n`);
  process.exit(1);
}

try {
  if (command === "version") {
    process.stdout.write(`naga ${naga.nagaVersion} (naga-wasm)\n`);
  } else {
    const source = readFileSync(0, "utf8");
    if (command === "glsl-to-wgsl") {
      const module = naga.parseGlsl(source, { stage: "fragment" });
      const info = naga.validate(module);
      process.stdout.write(naga.writeWgsl(module, info));
    } else if (command === "validate-wgsl") {
      naga.validate(naga.parseWgsl(source));
    } else {
      fail(new Error(`unknown command ${command}`));
    }
  }
} catch (error) {
  fail(error);
}
