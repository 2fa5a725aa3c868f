// Cable tension classification for the 3D view and the plots.
//
//   red   ("limit"): at or past a limit, t <= min or t >= max
//   amber ("near") : within NEAR_LIMIT_FRACTION of a limit value, t < min * 1.1 or t > max * 0.9
//   green ("ok")   : inside the band
//   grey           : no tension known (not a finite number, or no valid band)

export type TensionLevel = "ok" | "near" | "limit" | "unknown";

/** [1] An amber warning starts within this fraction of the limit value. */
export const NEAR_LIMIT_FRACTION = 0.1;

export function tensionLevel(
  tension: number, // [N]
  min: number, // [N]
  max: number, // [N]
  nearFraction: number = NEAR_LIMIT_FRACTION,
): TensionLevel {
  if (!Number.isFinite(tension) || !Number.isFinite(min) || !Number.isFinite(max) || max <= min) {
    return "unknown";
  }
  if (tension <= min || tension >= max) {
    return "limit";
  }
  const nearMin = min + Math.abs(min) * nearFraction;
  const nearMax = max - Math.abs(max) * nearFraction;
  if (tension < nearMin || tension > nearMax) {
    return "near";
  }
  return "ok";
}

/** High-contrast state colours (also used by the CSS in style.css). */
export const LEVEL_COLOURS: Record<TensionLevel, number> = {
  ok: 0x2ecc71,
  near: 0xffb000,
  limit: 0xff3b30,
  unknown: 0x8a8f98,
};

export function tensionColour(tension: number, min: number, max: number): number {
  return LEVEL_COLOURS[tensionLevel(tension, min, max)];
}

export function colourCss(colour: number): string {
  return `#${colour.toString(16).padStart(6, "0")}`;
}
