// povsky view: talking to the server (JSON endpoints and raw half/float arrays).

export class ServerError extends Error {}

/** The server does not answer at all (stopped, or no answer within a ping's timeout). */
export class ServerGone extends ServerError {}

const GONE = "the povsky view server does not answer";

function gone(err) {
  return new ServerGone(`${GONE} (${err.message}): is it still running?`);
}

// A busy server (its day tables are computed one at a time) answers 503 with Retry-After:
// the page waits that long and asks again, a few times, before it shows the error.
const BUSY_RETRIES = 6;

export async function json(url, options) {
  let response;
  for (let attempt = 0; ; attempt++) {
    try {
      response = await fetch(url, options);
    } catch (err) {
      throw gone(err);
    }
    if (response.status !== 503 || attempt >= BUSY_RETRIES) break;
    const wait = Math.min(10, Math.max(0.2, Number(response.headers.get("Retry-After")) || 1));
    await new Promise((resolve) => setTimeout(resolve, wait * 1000));
  }
  let body = null;
  try {
    body = await response.json();
  } catch (err) {
    throw new ServerError(`${url}: HTTP ${response.status}, not JSON`);
  }
  if (!response.ok) throw new ServerError(body && body.error ? body.error : `HTTP ${response.status}`);
  return body;
}

/** A raw array (povsky/view/arrays.py): {shape, dtype, data: Uint16Array | Float32Array}. */
export async function array(url) {
  let response;
  try {
    response = await fetch(url);
  } catch (err) {
    throw gone(err);
  }
  if (!response.ok) {
    let message = `HTTP ${response.status}`;
    try { message = (await response.json()).error || message; } catch (err) { /* keep */ }
    throw new ServerError(`${url}: ${message}`);
  }
  const buf = await response.arrayBuffer();
  const n = new DataView(buf).getUint32(0, true);
  const head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const offset = 4 + n;
  const data = head.dtype === "<f4" ? new Float32Array(buf, offset)
    : head.dtype === "<f2" ? new Uint16Array(buf, offset) : null;
  if (data === null) throw new ServerError(`${url}: unknown dtype ${head.dtype}`);
  return { shape: head.shape, dtype: head.dtype, data };
}

export function query(params) {
  return Object.entries(params).filter(([, v]) => v !== null && v !== undefined)
    .map(([k, v]) => `${encodeURIComponent(k)}=${encodeURIComponent(v)}`).join("&");
}

/** Whether the server still answers: a GET of /api/ping within timeoutMs (a ServerGone if
 * it refuses the connection or does not answer in time). */
export async function ping(timeoutMs) {
  const abort = new AbortController();
  const timer = setTimeout(() => abort.abort(), timeoutMs);
  try {
    const response = await fetch("/api/ping", { signal: abort.signal, cache: "no-store" });
    if (!response.ok) throw new ServerError(`/api/ping: HTTP ${response.status}`);
  } catch (err) {
    if (err instanceof ServerError) throw err;
    throw gone(abort.signal.aborted ? new Error(`no answer in ${timeoutMs / 1000} s`) : err);
  } finally {
    clearTimeout(timer);
  }
}
