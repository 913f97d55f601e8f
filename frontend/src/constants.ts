/**
 * Facts the page shares with the server, from shared/constants.json (one definition for both):
 * the canonical motion's frame rate and the range a manual style strength gamma may take.
 */
import constants from "@shared/constants.json";

const [gammaMin, gammaMax] = constants.gamma_range;
if (gammaMin === undefined || gammaMax === undefined) throw new Error("shared/constants.json: gamma_range needs [min, max]");

export const FPS: number = constants.fps;
export const GAMMA_RANGE = { min: gammaMin, max: gammaMax } as const;
