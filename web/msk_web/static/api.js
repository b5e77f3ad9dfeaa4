// HTTP client for the msk-opt API (docs/api.md): JSON, errors as ApiError, optional token.

const TOKEN_KEY = "msk-opt.token";

export function getToken() {
  try { return localStorage.getItem(TOKEN_KEY) || ""; } catch { return ""; }
}

export function setToken(value) {
  try {
    if (value) localStorage.setItem(TOKEN_KEY, value);
    else localStorage.removeItem(TOKEN_KEY);
  } catch { /* private mode: the token lives for this page only */ }
}

export class ApiError extends Error {
  constructor(status, detail) {
    super(typeof detail === "string" ? detail : `HTTP ${status}`);
    this.status = status;
    this.detail = detail;
  }
}

/** fetch(path) as JSON; POST bodies are JSON and carry the bearer token when one is set. */
export async function api(path, { method = "GET", body, signal } = {}) {
  const headers = { Accept: "application/json" };
  if (body !== undefined) headers["Content-Type"] = "application/json";
  const token = getToken();
  if (token && method !== "GET") headers.Authorization = `Bearer ${token}`;
  const res = await fetch(path, {
    method, headers, signal,
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  let data = null;
  const text = await res.text();
  if (text) {
    try { data = JSON.parse(text); } catch { data = { detail: text }; }
  }
  if (!res.ok) throw new ApiError(res.status, data && "detail" in data ? data.detail : text);
  return data;
}

/** A readable one-line message for any error. */
export function errorText(err) {
  if (err instanceof ApiError) {
    if (err.status === 401) return "401: this server needs an API token (top right).";
    if (Array.isArray(err.detail)) {
      return err.detail.map((d) => `${(d.loc || []).slice(1).join(".") || "spec"}: ${d.msg}`)
        .join("; ");
    }
    return `${err.status}: ${typeof err.detail === "string" ? err.detail : err.message}`;
  }
  return String(err && err.message ? err.message : err);
}

const scripts = new Map();

/** Load a classic script once (vendored UMD/IIFE builds), resolving when it has run. */
export function loadScript(src) {
  if (!scripts.has(src)) {
    scripts.set(src, new Promise((resolve, reject) => {
      const el = document.createElement("script");
      el.src = src;
      el.onload = () => resolve();
      el.onerror = () => { scripts.delete(src); reject(new Error(`could not load ${src}`)); };
      document.head.appendChild(el);
    }));
  }
  return scripts.get(src);
}

export function loadStyle(href) {
  if (!document.querySelector(`link[href="${href}"]`)) {
    const el = document.createElement("link");
    el.rel = "stylesheet";
    el.href = href;
    document.head.appendChild(el);
  }
}
