// `make test`: the served OpenAPI document checked by a third-party validator
// (@apidevtools/swagger-parser, pinned in package-lock.json: the OpenAPI 3.0 schema and every
// $ref), then every operation's operationId and every request body's example against its schema.
// Exit 1 with each problem on its own line.
import SwaggerParser from '@apidevtools/swagger-parser';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { OpenApi } from './openapi.mjs';
import { ROOT } from './helpers.mjs';

const file = join(ROOT, 'server', 'openapi.json');
const problems = [];
try {
  await SwaggerParser.validate(file);
} catch (e) {
  problems.push(`swagger-parser: ${e.message}`);
}
const api = new OpenApi(ROOT);
const ids = new Set();
let operations = 0;
for (const [path, item] of Object.entries(api.doc.paths))
  for (const [method, op] of Object.entries(item)) {
    operations++;
    if (!op.operationId) problems.push(`${method.toUpperCase()} ${path}: no operationId`);
    else if (ids.has(op.operationId)) problems.push(`${method.toUpperCase()} ${path}: operationId ${op.operationId} used twice`);
    ids.add(op.operationId);
  }
problems.push(...api.checkExamples());
if (problems.length) {
  console.error(`openapi: ${problems.length} errors\n  ${problems.join('\n  ')}`);
  process.exit(1);
}
const version = JSON.parse(readFileSync(join(ROOT, 'node_modules', '@apidevtools', 'swagger-parser', 'package.json'), 'utf8')).version;
console.log(`openapi: ${api.doc.openapi}, ${operations} operations, 0 errors (swagger-parser ${version}), every example body valid`);
