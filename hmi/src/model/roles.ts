// What each role may do in the HMI (mirrors the gateway's command policy; the gateway decides).
import type { Role, SessionState } from "./messages";

export interface Permissions {
  estop: boolean; // any client authenticated with a token
  operate: boolean; // motion, programs, magnets, I/O, teleop
  reset: boolean; // safety reset
}

export function permissionsFor(session: Pick<SessionState, "role" | "authenticated"> | null): Permissions {
  if (!session) {
    return { estop: false, operate: false, reset: false };
  }
  const role: Role = session.role;
  const operate = role === "ROLE_OPERATOR" || role === "ROLE_MAINTAINER";
  return {
    estop: session.authenticated,
    operate: operate && session.authenticated,
    reset: role === "ROLE_MAINTAINER" && session.authenticated,
  };
}

export function roleLabel(role: Role | undefined): string {
  switch (role) {
    case "ROLE_VIEWER":
      return "Viewer (read only)";
    case "ROLE_OPERATOR":
      return "Operator";
    case "ROLE_MAINTAINER":
      return "Maintainer";
    default:
      return "Unknown role";
  }
}
