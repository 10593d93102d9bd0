// The OpenAPI document (server/openapi.json) as a validator of the service's answers: every JSON
// response the API tests receive is checked against the document's schema for its operation,
// status and media type (tests/api/helpers.mjs), so the document cannot drift from the service.
// Ajv (pinned in package-lock.json) validates; the document's OpenAPI 3.0 schema forms are
// mapped to JSON Schema first (`nullable` Ajv reads itself; the boolean exclusiveMinimum of
// 3.0 becomes the numeric one).
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import Ajv from 'ajv';

const DOC_ID = 'openapi.json';

function toJsonSchema(node) {
  if (Array.isArray(node)) return node.map(toJsonSchema);
  if (!node || typeof node !== 'object') return node;
  const out = {};
  for (const [k, v] of Object.entries(node)) {
    if (k === '$ref' && typeof v === 'string' && v.startsWith('#/')) out[k] = DOC_ID + v;
    else out[k] = toJsonSchema(v);
  }
  if (typeof out.exclusiveMinimum === 'boolean') {
    if (out.exclusiveMinimum) out.exclusiveMinimum = out.minimum;
    else delete out.exclusiveMinimum;
    if (out.exclusiveMinimum !== undefined) delete out.minimum;
  }
  if (typeof out.exclusiveMaximum === 'boolean') {
    if (out.exclusiveMaximum) out.exclusiveMaximum = out.maximum;
    else delete out.exclusiveMaximum;
    if (out.exclusiveMaximum !== undefined) delete out.maximum;
  }
  return out;
}

const pointer = (segments) => '#/' + segments.map((s) => encodeURIComponent(String(s).replace(/~/g, '~0').replace(/\//g, '~1'))).join('/');

export class OpenApi {
  constructor(root) {
    this.doc = JSON.parse(readFileSync(join(root, 'server', 'openapi.json'), 'utf8'));
    this.ajv = new Ajv({ strict: false, allErrors: true });
    this.ajv.addFormat('date-time', /^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?(Z|[+-]\d\d:\d\d)$/);
    this.ajv.addSchema({ $id: DOC_ID, ...toJsonSchema(this.doc) });
    this.cache = new Map();
    // literal paths before templated ones, so /runs/{id} never takes what a literal names
    this.routes = Object.keys(this.doc.paths)
      .map((p) => ({ path: p, re: new RegExp('^' + p.replace(/[.]/g, '\\.').replace(/\{[^}]+\}/g, '[^/]+') + '$'), vars: (p.match(/\{/g) || []).length }))
      .sort((a, b) => a.vars - b.vars);
  }

  // The document's operation for method and URL path: {path, method, op} or undefined.
  operation(method, urlPath) {
    const m = method.toLowerCase() === 'head' ? 'get' : method.toLowerCase();
    for (const r of this.routes) {
      if (!r.re.test(urlPath)) continue;
      const op = this.doc.paths[r.path][m];
      return op ? { path: r.path, method: m, op } : undefined;
    }
    return undefined;
  }

  validator(segments) {
    const key = segments.join('\u0000');
    if (!this.cache.has(key)) this.cache.set(key, this.ajv.compile({ $ref: DOC_ID + pointer(segments) }));
    return this.cache.get(key);
  }

  // The problems of every request body example against its own schema.
  checkExamples() {
    const problems = [];
    for (const [path, item] of Object.entries(this.doc.paths))
      for (const [method, op] of Object.entries(item)) {
        const content = op.requestBody ? op.requestBody.content : {};
        for (const [media, m] of Object.entries(content)) {
          if (m.example === undefined) problems.push(`${method.toUpperCase()} ${path}: no example ${media} body`);
          else if (/json$/.test(media)) {
            const validate = this.validator(['paths', path, method, 'requestBody', 'content', media, 'schema']);
            if (!validate(m.example)) problems.push(`${method.toUpperCase()} ${path}: example: ${this.ajv.errorsText(validate.errors)}`);
          }
        }
      }
    return problems;
  }

  // The problems of a response against the document ([] when it agrees): the status must be
  // documented for the operation, a JSON body's media type too, and the body must match its
  // schema. Paths and methods the document does not have (static files, 404, 405) are not
  // checked here (the service test checks the route table).
  check(method, urlPath, status, contentType, body) {
    const found = this.operation(method, urlPath);
    if (!found) return [];
    const where = `${method.toUpperCase()} ${found.path} ${status}`;
    let segments = ['paths', found.path, found.method, 'responses', String(status)];
    let response = found.op.responses[String(status)];
    if (!response) return [`${where}: status not documented`];
    if (response.$ref) {
      segments = response.$ref.slice(2).split('/').map((s) => s.replace(/~1/g, '/').replace(/~0/g, '~'));
      response = segments.reduce((o, s) => o[s], this.doc);
    }
    const media = (contentType || '').split(';')[0].trim().toLowerCase();
    if (!media) return response.content && body !== undefined ? [`${where}: a body without a Content-Type`] : [];
    if (!response.content || !response.content[media]) return [`${where}: media type ${media} not documented`];
    if (!/json$/.test(media) || body === undefined) return [];
    const validate = this.validator([...segments, 'content', media, 'schema']);
    if (validate(body)) return [];
    return validate.errors.slice(0, 8).map((e) => `${where}: ${e.instancePath || '/'} ${e.message} ${JSON.stringify(e.params)}`);
  }
}
