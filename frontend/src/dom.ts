/** Small DOM helpers shared by the UI modules. */

export function el<T extends HTMLElement>(id: string): T {
  const e = document.getElementById(id);
  if (!e) throw new Error(`missing #${id}`);
  return e as T;
}

export function errorText(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}

export type MessageKind = "error" | "info";
export type ShowMessage = (text: string, kind?: MessageKind) => void;

/** A message line that hides itself after a while (errors stay longer). */
export function messenger(box: HTMLElement): ShowMessage {
  let timer: number | undefined;
  return (text, kind = "error") => {
    box.textContent = text;
    box.dataset.kind = kind;
    box.hidden = false;
    window.clearTimeout(timer);
    timer = window.setTimeout(() => (box.hidden = true), kind === "error" ? 8000 : 3000);
  };
}

/** Mark the button whose data-id is `id` as the current one. */
export function markCurrent(buttons: Iterable<HTMLButtonElement>, id: string | null): void {
  for (const b of buttons) {
    const active = b.dataset.id === id;
    b.classList.toggle("active", active);
    if (active) b.setAttribute("aria-current", "true");
    else b.removeAttribute("aria-current");
  }
}

/** True when a key press belongs to a text field, not to the page's shortcuts. */
export function isTyping(target: EventTarget | null): boolean {
  const t = target as HTMLElement | null;
  if (!t) return false;
  if (t instanceof HTMLInputElement) return t.type !== "checkbox" && t.type !== "range" && t.type !== "button" && t.type !== "file";
  return t instanceof HTMLSelectElement || t instanceof HTMLTextAreaElement || t.isContentEditable;
}
