// The gateway WebSocket URL from the page URL: same host and port as the page (the gateway serves
// the HMI), ws: for http: and wss: for https:, the access token as ?token=. An optional
// ?gateway=host:port in the page URL points the HMI at another gateway (development with vite).

export interface PageLocation {
  protocol: string; // "http:" | "https:"
  host: string; // host[:port]
  search: string; // "?token=..."
}

export function tokenFromSearch(search: string): string | null {
  const token = new URLSearchParams(search).get("token");
  return token && token.length > 0 ? token : null;
}

export function gatewayUrl(location: PageLocation, token: string | null): string {
  const params = new URLSearchParams(location.search);
  const scheme = location.protocol === "https:" ? "wss:" : "ws:";
  const host = params.get("gateway") || location.host;
  const url = new URL(`${scheme}//${host}/`);
  if (token) {
    url.searchParams.set("token", token);
  }
  return url.toString();
}

/** Reconnection delays: 0.5 s doubling to 10 s, with up to 20 % jitter against reconnect storms. */
export function backoffDelayMs(attempt: number, random: () => number = Math.random): number {
  const base = Math.min(10_000, 500 * 2 ** Math.max(0, attempt));
  return Math.round(base * (1 + 0.2 * random()));
}

/** Hides the token in anything shown on screen or logged. */
export function redactToken(url: string): string {
  return url.replace(/([?&]token=)[^&]*/, "$1***");
}
