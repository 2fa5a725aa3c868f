// The login session with the gateway: the access token is sent once (POST /api/session, in a
// header, never in a URL) and exchanged for an HttpOnly session cookie that the browser then sends
// with the WebSocket upgrade and keeps across reloads. The token is removed from the address bar
// (history.replaceState) so it does not stay in the history, bookmarks or screenshots.

export interface LoginIdentity {
  role: string; // "viewer" | "operator" | "maintainer"
  name: string;
  lifetime_s: number; // [s] of a new session
}

export type LoginResult =
  | { kind: "session"; identity: LoginIdentity } // cookie set: connect without a token
  | { kind: "refused"; status: number; reason: string } // wrong token, too many attempts, foreign origin
  | { kind: "unsupported" }; // no session API here (another gateway through ?gateway=): keep the token in memory

type Fetch = (input: string, init?: RequestInit) => Promise<Response>;

const SESSION_PATH = "/api/session";

async function readIdentity(response: Response): Promise<LoginIdentity | null> {
  try {
    const body = (await response.json()) as Partial<LoginIdentity> & { session?: boolean };
    if (typeof body.role === "string" && typeof body.name === "string") {
      return { role: body.role, name: body.name, lifetime_s: Number(body.lifetime_s ?? 0) };
    }
  } catch {
    // not JSON: not the gateway's session API
  }
  return null;
}

/** Exchanges `token` for a session cookie. */
export async function login(token: string, fetchImpl: Fetch = fetch): Promise<LoginResult> {
  let response: Response;
  try {
    response = await fetchImpl(SESSION_PATH, {
      method: "POST",
      headers: { Authorization: `Bearer ${token}` },
      credentials: "same-origin",
      cache: "no-store",
    });
  } catch {
    return { kind: "unsupported" };
  }
  if (response.ok) {
    const identity = await readIdentity(response);
    return identity ? { kind: "session", identity } : { kind: "unsupported" };
  }
  if (response.status === 401 || response.status === 403 || response.status === 429) {
    const text = await response.text().catch(() => "");
    let reason = text.trim();
    try {
      reason = (JSON.parse(text) as { error?: string }).error ?? reason;
    } catch {
      // plain text answer
    }
    return { kind: "refused", status: response.status, reason };
  }
  return { kind: "unsupported" };
}

/** The identity of the live session cookie, or null (none, expired or revoked). */
export async function currentSession(fetchImpl: Fetch = fetch): Promise<LoginIdentity | null> {
  try {
    const response = await fetchImpl(SESSION_PATH, { method: "GET", credentials: "same-origin", cache: "no-store" });
    return response.ok ? await readIdentity(response) : null;
  } catch {
    return null;
  }
}

/** Ends the session (the gateway clears the cookie). */
export async function logout(fetchImpl: Fetch = fetch): Promise<void> {
  try {
    await fetchImpl(SESSION_PATH, { method: "DELETE", credentials: "same-origin", cache: "no-store" });
  } catch {
    // the cookie expires on its own
  }
}

/** `href` without its `token` query parameter (the rest of the query and the fragment stay). */
export function urlWithoutToken(href: string): string {
  const url = new URL(href);
  url.searchParams.delete("token");
  return url.toString();
}
