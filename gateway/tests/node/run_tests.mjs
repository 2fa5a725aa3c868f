// ctest entry point of the Node gateway tests. Exits 77 (ctest: skipped) when the dependencies are
// not installed; install them once with
//   npm ci --prefix gateway/tests/node
import { spawnSync } from "node:child_process";
import { existsSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const required = ["@foxglove/ws-protocol", "@foxglove/schemas", "protobufjs", "ws"];
const missing = required.filter((name) => !existsSync(join(here, "node_modules", name, "package.json")));
if (missing.length > 0) {
  console.log(
    `SKIPPED: node modules missing (${missing.join(", ")}); run 'npm ci --prefix gateway/tests/node' first`,
  );
  process.exit(77);
}
if (!process.env.CDPR_GATEWAY_TEST_SERVER) {
  console.error("CDPR_GATEWAY_TEST_SERVER is not set (path of cdpr-gateway-test-server; ctest sets it)");
  process.exit(1);
}
const result = spawnSync(process.execPath, ["--test", join(here, "gateway_client.test.mjs"), join(here, "tls_client.test.mjs")], {
  stdio: "inherit",
  timeout: 80_000,
});
process.exit(result.status ?? 1);
