// Writes the .proto file of every Foxglove well-known message schema into OUT_DIR/foxglove/, with
// the generator @foxglove/schemas ships (generateProto, the one Foxglove's own .proto files come
// from). Run by idl/foxglove/CMakeLists.txt at build time:
//   node generate_proto.mjs OUT_DIR
import { mkdirSync, readFileSync, writeFileSync } from "node:fs";
import { createRequire } from "node:module";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const require = createRequire(join(here, "package.json"));
const outDir = process.argv[2];
if (!outDir) {
  console.error("usage: node generate_proto.mjs OUT_DIR");
  process.exit(2);
}
let schemas;
try {
  schemas = require("@foxglove/schemas/internal");
} catch (error) {
  console.error(`@foxglove/schemas is not installed in ${here} (deploy/build runs npm ci there): ${error.message}`);
  process.exit(1);
}
const { foxgloveMessageSchemas, foxgloveEnumSchemas, generateProto } = schemas;
const version = JSON.parse(readFileSync(require.resolve("@foxglove/schemas/package.json"), "utf8")).version;
mkdirSync(join(outDir, "foxglove"), { recursive: true });
let count = 0;
for (const schema of Object.values(foxgloveMessageSchemas)) {
  const enums = Object.values(foxgloveEnumSchemas).filter((e) => e.parentSchemaName === schema.name);
  const text = generateProto(schema, enums);
  writeFileSync(join(outDir, "foxglove", `${schema.name}.proto`), text);
  ++count;
}
console.log(`@foxglove/schemas ${version}: ${count} .proto files in ${join(outDir, "foxglove")}`);
