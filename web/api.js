// The page's only way to poreflowd: /api/v1 as JSON, the token on every POST, and one shared
// event stream whose changes the views subscribe to.

export class ApiError extends Error {
  constructor(status, message, field) {
    super(message);
    this.status = status;
    this.field = field || '';
  }
}

const tokenKey = 'poreflow.token';
export const token = () => sessionStorage.getItem(tokenKey) || '';
export function setToken(value) {
  if (value) sessionStorage.setItem(tokenKey, value);
  else sessionStorage.removeItem(tokenKey);
}

async function request(method, path, body) {
  const headers = {};
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  if (method !== 'GET' && token()) headers.Authorization = `Bearer ${token()}`;
  let res;
  try {
    res = await fetch(`/api/v1${path}`, {method, headers, body: body === undefined ? undefined : JSON.stringify(body)});
  } catch (e) {
    throw new ApiError(0, `no answer from poreflowd (${e.message})`, '');
  }
  const text = await res.text();
  let data = null;
  try {
    data = text ? JSON.parse(text) : null;
  } catch {
    data = null;
  }
  if (!res.ok) throw new ApiError(res.status, data?.error ?? `HTTP ${res.status}`, data?.field);
  return data;
}

export const get = (path) => request('GET', path);
export const post = (path, body = {}) => request('POST', path, body);

// The event stream: every committed job or sweep change. On a reconnect the views refetch,
// since the stream resumes from "now".
const listeners = new Set();
export function onEvent(fn) {
  listeners.add(fn);
  return () => listeners.delete(fn);
}
function emit(type, data) {
  for (const fn of [...listeners]) fn(type, data);
}

export function connectEvents(status, retry_ms = 10000) {
  const source = new EventSource('/api/v1/events');
  let opened = false;
  source.onopen = () => {
    status.textContent = 'live';
    status.dataset.state = 'live';
    if (opened) emit('reconnect', {});
    opened = true;
  };
  source.onerror = () => {
    status.textContent = 'reconnecting';
    status.dataset.state = 'down';
    // A refused stream (503: the daemon's stream limit) is closed for good: open a new one later.
    if (source.readyState === EventSource.CLOSED) {
      setTimeout(() => {
        connectEvents(status, retry_ms);
        emit('reconnect', {});
      }, retry_ms);
    }
  };
  for (const type of ['job', 'sweep', 'lost'])
    source.addEventListener(type, (ev) => emit(type, JSON.parse(ev.data)));
  return source;
}

/// fn at most once per interval_ms, the last call always honoured: events coalesce into one refetch.
export function coalesce(fn, interval_ms = 1000) {
  let timer = null, pending = false, last = 0;
  const run = async () => {
    timer = null;
    pending = false;
    last = Date.now();
    try {
      await fn();
    } catch (e) {
      console.warn(e);
    }
  };
  return () => {
    if (pending) return;
    pending = true;
    timer = setTimeout(run, Math.max(0, interval_ms - (Date.now() - last)));
  };
}

/// For a view's refetches: each call starts a new one and returns whether it is still the
/// newest, so that a slow answer cannot overwrite what a later one drew.
export function newest() {
  let generation = 0;
  return () => {
    const mine = ++generation;
    return () => mine === generation;
  };
}
