// The OpenAPI document's example request bodies are requests the service accepts: each is sent
// to its route and answered 2xx (the answers checked against the document like every other,
// helpers.mjs). The document's validity itself is `make openapi-check`.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startServer, openapi } from './helpers.mjs';

let srv;
before(async () => { srv = await startServer({ workers: 1 }); });
after(async () => { await srv.cleanup(); });

test('every example request body of the document is accepted by its route', { timeout: 60000 }, async () => {
  const sent = [];
  let runId;
  // routes without path parameters first: the run they create is the one PATCH renames
  const ops = [];
  for (const [path, item] of Object.entries(openapi.doc.paths))
    for (const [method, op] of Object.entries(item))
      if (op.requestBody) ops.push({ path, method, op });
  ops.sort((a, b) => a.path.includes('{') - b.path.includes('{'));
  for (const { path, method, op } of ops) {
    for (const [media, m] of Object.entries(op.requestBody.content)) {
      const url = path.replace('{id}', runId);
      const admin = op.security.length && path === '/api/v1/teams';
      const body = media === 'text/csv' ? { raw: m.example, headers: { 'content-type': 'text/csv' } } : { body: m.example };
      const r = await srv.call(method.toUpperCase(), url + (media === 'text/csv' ? '?name=ramp-csv' : ''),
        { ...body, ...(admin ? { token: srv.admin } : {}) });
      assert.ok(r.status >= 200 && r.status < 300, `${method} ${path} (${media}): ${r.status} ${r.text}`);
      if (path === '/api/v1/runs' && method === 'post') runId = r.json.id;
      sent.push(`${method} ${path} ${media}`);
    }
  }
  assert.equal(sent.length, 10, sent.join('\n'));
});
