import { describe, expect, it } from "vitest";

import { currentSession, login, urlWithoutToken } from "../src/connection/session";

function reply(status: number, body: unknown): Response {
  return new Response(typeof body === "string" ? body : JSON.stringify(body), { status });
}

describe("login session", () => {
  it("sends the token once in an Authorization header, never in the URL", async () => {
    const calls: { url: string; init?: RequestInit }[] = [];
    const result = await login("secret-token-0123456789", async (url, init) => {
      calls.push({ url, init });
      return reply(200, { role: "operator", name: "olga", lifetime_s: 28800, session: true });
    });
    expect(result).toEqual({ kind: "session", identity: { role: "operator", name: "olga", lifetime_s: 28800 } });
    expect(calls).toHaveLength(1);
    expect(calls[0].url).toBe("/api/session");
    expect(calls[0].url).not.toContain("secret");
    expect(calls[0].init?.method).toBe("POST");
    expect((calls[0].init?.headers as Record<string, string>).Authorization).toBe("Bearer secret-token-0123456789");
  });

  it("reports a refused token with the gateway's reason", async () => {
    const result = await login("wrong", async () => reply(401, { error: "invalid token" }));
    expect(result).toEqual({ kind: "refused", status: 401, reason: "invalid token" });
    const throttled = await login("wrong", async () => reply(429, "too many failed logins from 10.0.0.7: try again later\n"));
    expect(throttled.kind).toBe("refused");
  });

  it("falls back to the token in memory where the server has no session API", async () => {
    expect(await login("t", async () => reply(404, "not found"))).toEqual({ kind: "unsupported" });
    expect(await login("t", async () => reply(200, "<html></html>"))).toEqual({ kind: "unsupported" });
  });

  it("finds the live session of a reload, and none after logout", async () => {
    expect(await currentSession(async () => reply(200, { role: "viewer", name: "wall", lifetime_s: 60, session: true }))).toEqual({
      role: "viewer",
      name: "wall",
      lifetime_s: 60,
    });
    expect(await currentSession(async () => reply(200, { session: false }))).toBeNull();
  });

  it("removes only the token from the page URL", () => {
    expect(urlWithoutToken("https://panel:8765/?token=abc&gateway=x:1#top")).toBe("https://panel:8765/?gateway=x%3A1#top");
    expect(urlWithoutToken("https://panel:8765/?token=abc")).toBe("https://panel:8765/");
  });
});
