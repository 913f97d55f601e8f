/** DOM for the gesture library: the grouped unit list and the info card over the stage. */
import { prettyType, type LibraryUnit, type UnitGroup } from "./library";
import { formatTime } from "./sampleList";

function node<K extends keyof HTMLElementTagNameMap>(tag: K, className: string, text?: string): HTMLElementTagNameMap[K] {
  const e = document.createElement(tag);
  if (className) e.className = className;
  if (text !== undefined) e.textContent = text;
  return e;
}

export interface ListOptions {
  /** Open every group (while filtering). */
  readonly openAll: boolean;
  /** Types the user has opened. */
  readonly openTypes: ReadonlySet<string>;
  /** Shown when `groups` is empty. */
  readonly emptyText: string;
}

/** One `<details>` per type ("Fingers three", count), one `button.unit` per unit. */
export function renderUnitList(container: HTMLElement, groups: readonly UnitGroup[], opts: ListOptions): void {
  const frag = document.createDocumentFragment();
  for (const group of groups) {
    const details = node("details", "group");
    details.open = opts.openAll || opts.openTypes.has(group.type);
    details.dataset.type = group.type;
    const summary = node("summary", "");
    summary.append(node("span", "", group.title), node("span", "badge", String(group.units.length)));
    details.appendChild(summary);
    const ul = node("ul", "");
    for (const u of group.units) {
      const button = node("button", "unit");
      button.type = "button";
      button.dataset.id = u.id;
      button.dataset.type = u.type;
      button.dataset.source = u.source;
      button.title = u.description || u.id;
      const info = [u.source, formatTime(u.duration)].join(" · ");
      button.append(node("span", "name", u.id), node("span", "info", u.mirrored ? `⇄ ${info}` : info));
      if (u.mirrored) button.setAttribute("aria-description", "mirrored left-right");
      const li = node("li", "");
      li.appendChild(button);
      ul.appendChild(li);
    }
    details.appendChild(ul);
    frag.appendChild(details);
  }
  if (groups.length === 0) frag.appendChild(node("p", "empty", opts.emptyText));
  container.replaceChildren(frag);
}

/** Fill the info card: type, id · source · duration, description, example sentences, keywords. */
export function renderUnitCard(card: HTMLElement, unit: LibraryUnit): void {
  const title = card.querySelector<HTMLElement>(".card-title");
  const body = card.querySelector<HTMLElement>(".card-body");
  if (!title || !body) throw new Error("unit card needs .card-title and .card-body");
  title.textContent = prettyType(unit.type);
  const meta = [unit.id, unit.source, formatTime(unit.duration), unit.mirrored ? "mirrored" : ""].filter(Boolean).join(" · ");
  const parts: HTMLElement[] = [node("p", "card-meta", meta)];
  if (unit.description) parts.push(node("p", "card-description", unit.description));
  if (unit.sentences.length > 0) {
    const ul = node("ul", "card-sentences");
    ul.setAttribute("aria-label", "Example sentences");
    for (const s of unit.sentences) ul.appendChild(node("li", "", s));
    parts.push(ul);
  }
  if (unit.keywords.length > 0) {
    const kw = node("p", "card-keywords");
    kw.setAttribute("aria-label", "Keywords");
    for (const k of unit.keywords) kw.appendChild(node("span", "chip", k));
    parts.push(kw);
  }
  if (unit.licence) parts.push(node("p", "card-licence", unit.licence));
  body.replaceChildren(...parts);
  card.dataset.id = unit.id;
  card.hidden = false;
}

/**
 * Keyboard in a list: ↓ in the filter box goes to the first row, ↑ / ↓ move between rows,
 * ↑ on the first row goes back to the filter, Enter in the filter plays the first row.
 */
export function enableRowKeys(filter: HTMLInputElement, list: HTMLElement, rowSelector: string): void {
  const rows = () => [...list.querySelectorAll<HTMLButtonElement>(rowSelector)].filter((b) => b.offsetParent !== null);
  filter.addEventListener("keydown", (ev) => {
    if (ev.key === "ArrowDown") {
      const first = rows()[0];
      if (first) {
        ev.preventDefault();
        first.focus();
      }
    } else if (ev.key === "Enter") {
      ev.preventDefault();
      rows()[0]?.click();
    }
  });
  list.addEventListener("keydown", (ev) => {
    if (ev.key !== "ArrowDown" && ev.key !== "ArrowUp") return;
    const current = (ev.target as HTMLElement).closest<HTMLButtonElement>(rowSelector);
    if (!current) return;
    const all = rows();
    const i = all.indexOf(current) + (ev.key === "ArrowDown" ? 1 : -1);
    ev.preventDefault();
    if (i < 0) filter.focus();
    else all[Math.min(i, all.length - 1)]?.focus();
  });
}
