/**
 * The character chooser (`#character`, also `?character=<id>|capsules`): a bundled character
 * (fetched once, kept), the capsule mannequin, or the user's own GLB (`#avatar-input` or a drop).
 */
import { loadAvatar, type Avatar } from "./avatar";
import { BUNDLED_CHARACTERS, characterUrl, DEFAULT_CHARACTER, findCharacter, type CharacterChoice } from "./characters";
import { el, errorText, type ShowMessage } from "./dom";
import { canonicalSkeleton } from "./skeleton";
import type { Viewer } from "./viewer";

const CAPSULES = "capsules";
const OWN = "own";

/** `?character=` as a choice (unknown or absent: the default). */
export function characterFromSearch(search: string): CharacterChoice {
  const id = new URLSearchParams(search).get("character");
  if (id === CAPSULES) return { kind: "capsules" };
  return id && findCharacter(id) ? { kind: "bundled", id } : DEFAULT_CHARACTER;
}

/** The chooser's text for a choice: "mannequin-f", "capsules", "own:<file name>". */
export function choiceLabel(c: CharacterChoice): string {
  return c.kind === "bundled" ? c.id : c.kind === "capsules" ? CAPSULES : `${OWN}:${c.name}`;
}

export class CharacterPicker {
  private readonly bundled = new Map<string, Promise<Avatar>>();
  private shown: CharacterChoice = { kind: "capsules" };
  /** Bumped by every choice, so a slow load can't replace a newer one. */
  private token = 0;
  private readonly ui = {
    select: el<HTMLSelectElement>("character"),
    input: el<HTMLInputElement>("avatar-input"),
    label: el<HTMLElement>("avatar-label"),
    hint: el<HTMLElement>("avatar-hint"),
  };

  constructor(
    private readonly viewer: Viewer,
    private readonly showMessage: ShowMessage,
  ) {
    const { select, input } = this.ui;
    const options = [...BUNDLED_CHARACTERS.map((c) => [c.id, c.label]), [CAPSULES, "Capsule mannequin"], [OWN, "Your own GLB…"]];
    select.replaceChildren(
      ...options.map(([value, text]) => {
        const o = document.createElement("option");
        o.value = value as string;
        o.textContent = text as string;
        return o;
      }),
    );
    select.addEventListener("change", () => {
      if (select.value === OWN) {
        select.value = this.selectValue(this.shown); // until a file is there
        input.click();
      } else {
        void this.choose(select.value === CAPSULES ? { kind: "capsules" } : { kind: "bundled", id: select.value });
      }
    });
    input.addEventListener("change", () => {
      const file = input.files?.[0];
      if (file) void this.openOwn(file);
      input.value = "";
    });
  }

  /** What stands on the stage now. */
  get current(): CharacterChoice {
    return this.shown;
  }

  private selectValue(c: CharacterChoice): string {
    return c.kind === "bundled" ? c.id : c.kind === "capsules" ? CAPSULES : OWN;
  }

  private show(choice: CharacterChoice, avatar: Avatar | null, name: string): void {
    this.viewer.setAvatar(avatar);
    this.shown = choice;
    if (choice.kind === "own" && !this.ui.select.querySelector(`option[value="${OWN}"]`)?.textContent?.includes(choice.name)) {
      (this.ui.select.querySelector(`option[value="${OWN}"]`) as HTMLOptionElement).textContent = `Your own: ${choice.name}`;
    }
    this.ui.select.value = this.selectValue(choice);
    this.ui.label.textContent = `Character: ${name}`;
    this.ui.hint.textContent = avatar
      ? `${avatar.mappedJoints} of ${canonicalSkeleton.joints.length} joints mapped · drop a rigged .glb (Mixamo or Unreal-mannequin names) to use your own`
      : "drop a rigged .glb (Mixamo or Unreal-mannequin bone names) to use your own";
    if (avatar?.map.missing.length) console.info(`character: no bones for ${avatar.map.missing.join(", ")}`);
  }

  async choose(choice: CharacterChoice): Promise<void> {
    const mine = ++this.token;
    if (choice.kind !== "bundled") {
      if (choice.kind === "capsules") this.show(choice, null, "capsule mannequin");
      return;
    }
    const info = findCharacter(choice.id);
    if (!info) return this.showMessage(`No character ${choice.id}`);
    let request = this.bundled.get(choice.id);
    if (!request) {
      request = fetch(characterUrl(choice.id))
        .then((res) => {
          if (!res.ok) throw new Error(`HTTP ${res.status}`);
          return res.arrayBuffer();
        })
        .then((data) => loadAvatar(data, canonicalSkeleton, 0));
      this.bundled.set(choice.id, request);
    }
    try {
      const avatar = await request;
      if (mine === this.token) this.show(choice, avatar, info.label);
    } catch (e) {
      this.bundled.delete(choice.id);
      if (mine === this.token) this.showMessage(`Could not load the character ${info.label}: ${errorText(e)}`);
    }
  }

  /** The user's own rigged GLB (chosen or dropped). */
  async openOwn(file: File): Promise<void> {
    const mine = ++this.token;
    try {
      const avatar = await loadAvatar(await file.arrayBuffer(), canonicalSkeleton, 0);
      if (mine === this.token) this.show({ kind: "own", name: file.name }, avatar, file.name);
    } catch (e) {
      if (mine === this.token) this.showMessage(`Could not use ${file.name} as a character: ${errorText(e)}`);
    }
  }
}
