// Validates Kubernetes objects against the API's JSON schemas as the npm package kubernetes-models
// ships them. usage: node k8s_schema.mjs NODE_MODULES < objects.json ([{"file", "doc"}, ...]);
// prints one line per object, exits 1 if any is invalid.
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { pathToFileURL } from "node:url";

const modules = process.argv[2];
const objects = JSON.parse(readFileSync(0, "utf8"));
let invalid = 0;
for (const { file, doc } of objects) {
  // apps/v1 -> kubernetes-models/apps/v1/Deployment.js; the core group's v1 -> kubernetes-models/v1/
  const where = `${file}: ${doc.kind} ${doc.metadata?.name ?? ""}`;
  const path = join(modules, "kubernetes-models", doc.apiVersion, `${doc.kind}.js`);
  try {
    const Kind = (await import(pathToFileURL(path).href))[doc.kind];
    new Kind(doc).validate();
    console.log(`valid: ${where} (${doc.apiVersion})`);
  } catch (e) {
    invalid++;
    console.log(`INVALID: ${where} (${doc.apiVersion}): ${e.message}`);
  }
}
process.exit(invalid ? 1 : 0);
