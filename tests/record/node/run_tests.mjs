// ctest entry point of the MCAP read-back test. Exits 77 (ctest: skipped) when the dependencies
// are not installed; install them once with
//   npm ci --prefix tests/record/node
import { spawnSync } from "node:child_process";
import { existsSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const required = ["@mcap/core", "protobufjs", "fzstd", "lz4js"];
const missing = required.filter((name) => !existsSync(join(here, "node_modules", name, "package.json")));
if (missing.length > 0) {
  console.log(`SKIPPED: node modules missing (${missing.join(", ")}); run 'npm ci --prefix tests/record/node' first`);
  process.exit(77);
}
if (!process.env.CDPR_RECORD_SAMPLE_WRITER) {
  console.error("CDPR_RECORD_SAMPLE_WRITER is not set (path of record_sample_writer; ctest sets it)");
  process.exit(1);
}
const result = spawnSync(process.execPath, ["--test", join(here, "read_mcap.test.mjs")], {
  stdio: "inherit",
  timeout: 80_000,
});
process.exit(result.status ?? 1);
