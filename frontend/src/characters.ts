/**
 * The characters the stage offers: the bundled CC0 Quaternius ones (frontend/public/avatars,
 * made by scripts/convert-avatars.mjs), the capsule mannequin drawn from the skeleton itself,
 * and the user's own GLB. The app opens on the first bundled one.
 */

export interface BundledCharacter {
  readonly id: string;
  readonly label: string;
  /** Rig the file uses (for the card): its bone names are mapped to the canonical joints. */
  readonly rig: "unreal" | "quaternius-modular";
}

export const BUNDLED_CHARACTERS: readonly BundledCharacter[] = [
  { id: "mannequin-f", label: "Mannequin", rig: "unreal" },
  { id: "woman-casual", label: "Woman, casual", rig: "quaternius-modular" },
  { id: "man-hoodie", label: "Man, hoodie", rig: "quaternius-modular" },
  { id: "woman-suit", label: "Woman, suit", rig: "quaternius-modular" },
  { id: "man-suit", label: "Man, suit", rig: "quaternius-modular" },
];

/** What stands on the stage. */
export type CharacterChoice =
  | { readonly kind: "bundled"; readonly id: string }
  | { readonly kind: "capsules" }
  | { readonly kind: "own"; readonly name: string };

export const DEFAULT_CHARACTER: CharacterChoice = { kind: "bundled", id: "mannequin-f" };

/** URL of a bundled character's GLB, relative to the page (the built app serves public/avatars/ at avatars/). */
export function characterUrl(id: string): string {
  return `avatars/${encodeURIComponent(id)}.glb`;
}

export function findCharacter(id: string): BundledCharacter | undefined {
  return BUNDLED_CHARACTERS.find((c) => c.id === id);
}
