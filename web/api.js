// api.js — the daemon's JSON API (API.md "HTTP"), one function per endpoint. Every call
// resolves to { status, body } so callers can tell 422 (errors) from 200 (data); only a
// network failure rejects.

const BASE = '/api/v1';

async function call(method, path, body) {
  const init = { method, headers: {} };
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = typeof body === 'string' ? body : JSON.stringify(body);
  }
  const res = await fetch(BASE + path, init);
  const text = await res.text();
  let data = null;
  try {
    data = text ? JSON.parse(text) : null;
  } catch {
    data = { error: { code: 'bad_response', message: text.slice(0, 200), path: '' } };
  }
  return { status: res.status, body: data };
}

/** The list may come bare or wrapped in an object under key. */
function list(body, key) {
  if (Array.isArray(body)) return body;
  if (body && Array.isArray(body[key])) return body[key];
  return [];
}

export async function examples() {
  const r = await call('GET', '/examples');
  return list(r.body, 'examples');
}

export const validate = (text) => call('POST', '/validate', text);
export const submit = (text) => call('POST', '/designs', text);
export const job = (id) => call('GET', `/jobs/${encodeURIComponent(id)}`);
export const result = (id) => call('GET', `/jobs/${encodeURIComponent(id)}/result`);
export const cancel = (id) => call('DELETE', `/jobs/${encodeURIComponent(id)}`);

export async function jobs(limit = 15) {
  const r = await call('GET', `/jobs?limit=${limit}`);
  return list(r.body, 'jobs');
}

// Parameter studies (API.md "Sweeps").
export const submitSweep = (body) => call('POST', '/sweeps', body);
export const sweep = (id) => call('GET', `/sweeps/${encodeURIComponent(id)}`);
export const cancelSweep = (id) => call('DELETE', `/sweeps/${encodeURIComponent(id)}`);
/** URL of a study's table: format "csv" or "json". */
export const sweepTableUrl = (id, format) => `${BASE}/sweeps/${encodeURIComponent(id)}/table?format=${format}`;

/** URL of a result download: format is "" (JSON), "csv" or "vtk". */
export function downloadUrl(id, format) {
  const u = `${BASE}/jobs/${encodeURIComponent(id)}/result`;
  return format ? `${u}?format=${format}` : u;
}

/**
 * Errors of an API answer as [{path, message}]: the validator's "errors" list, or the one
 * error object of API.md.
 */
export function errorsOf(body) {
  if (!body) return [{ path: '', message: 'no answer from the server' }];
  const out = [];
  if (Array.isArray(body.errors)) {
    for (const e of body.errors) out.push({ path: e.path || '', message: e.message || String(e) });
  }
  if (!out.length && body.error) out.push({ path: body.error.path || '', message: body.error.message || body.error.code });
  return out;
}
