// The server's API (docs/web.md): JSON commands, the map, and the live event stream.

const token = new URLSearchParams(location.search).get('token') || '';

function withToken(path) {
  if (!token) return path;
  return path + (path.includes('?') ? '&' : '?') + 'token=' + encodeURIComponent(token);
}

function headers(extra = {}) {
  const h = {...extra};
  if (token) h.Authorization = 'Bearer ' + token;
  return h;
}

// POSTs a JSON body; resolves to {ok, status, body} (body: the parsed JSON answer).
export async function post(path, body = {}) {
  const res = await fetch(path, {
    method: 'POST',
    headers: headers({'Content-Type': 'application/json'}),
    body: JSON.stringify(body),
  });
  let parsed = {};
  try {
    parsed = await res.json();
  } catch (e) {
    parsed = {error: {code: 'bad_answer', message: `HTTP ${res.status}`}};
  }
  return {ok: res.ok, status: res.status, body: parsed};
}

export async function getJson(path) {
  const res = await fetch(path, {headers: headers()});
  const body = await res.json();
  if (!res.ok) throw new Error(body?.error?.message || `HTTP ${res.status}`);
  return body;
}

// Decodes /api/map's base64 cells into a Uint8Array (0 unknown, 1 free, 2 occupied).
export function decodeCells(map) {
  const bin = atob(map.cells);
  const cells = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) cells[i] = bin.charCodeAt(i);
  return cells;
}

export async function getMap(layer) {
  const map = await getJson('/api/map?layer=' + layer);
  map.data = decodeCells(map);
  return map;
}

export function imageUrl(name, version) {
  return withToken(`/api/${name}?v=${version}`);
}

// Opens the event stream; calls onState(state) for every state event.
export function openEvents(onState, onError) {
  const source = new EventSource(withToken('/api/events'));
  source.addEventListener('state', (e) => onState(JSON.parse(e.data)));
  source.onerror = () => onError && onError();
  return source;
}
