/** The history of takes: list maths (merge, labels) and the list's DOM. */
import { formatTime } from "./sampleList";
import type { Take } from "./takesApi";

/** Insert or replace `take` in a newest-first list. */
export function mergeTake(list: readonly Take[], take: Take): Take[] {
  const rest = list.filter((t) => t.id !== take.id);
  const i = rest.findIndex((t) => t.created < take.created);
  return i < 0 ? [...rest, take] : [...rest.slice(0, i), take, ...rest.slice(i)];
}

/** "13 Dec 15:15" in the viewer's time zone ("" for a missing or bad date). */
export function formatCreated(iso: string, locale?: string): string {
  const d = new Date(iso);
  if (!iso || Number.isNaN(d.getTime())) return "";
  return d.toLocaleString(locale, { day: "numeric", month: "short", hour: "2-digit", minute: "2-digit" });
}

/** One line under the take's name: duration, style, gamma, or where it stands. */
export function takeSummary(t: Take): string {
  const parts: string[] = [];
  if (t.duration !== null) parts.push(formatTime(t.duration));
  if (t.style) parts.push(`“${t.style}”`);
  if (t.status === "done" && t.gamma !== null) parts.push(`γ ${t.gamma.toFixed(2)}`);
  if (t.status === "queued") parts.push("waiting");
  if (t.status === "running") parts.push(`${t.stage ?? "working"} ${Math.round(t.progress * 100)}%`);
  if (t.status === "failed") parts.push("failed");
  return parts.join(" · ");
}

/** Render the list: one row per take (button to play it, × to delete it). */
export function renderTakeList(container: HTMLElement, takes: readonly Take[], currentId: string | null): void {
  const frag = document.createDocumentFragment();
  for (const t of takes) {
    const li = document.createElement("li");
    li.className = "take-row";
    const open = document.createElement("button");
    open.type = "button";
    open.className = "take";
    open.dataset.id = t.id;
    open.dataset.status = t.status;
    open.disabled = t.status !== "done";
    open.title = t.error ?? t.id;
    if (t.id === currentId) {
      open.classList.add("active");
      open.setAttribute("aria-current", "true");
    }
    const name = document.createElement("span");
    name.className = "name";
    name.textContent = t.filename;
    const when = document.createElement("span");
    when.className = "when";
    when.textContent = formatCreated(t.created);
    const info = document.createElement("span");
    info.className = "info";
    info.textContent = takeSummary(t);
    open.append(name, when, info);
    const del = document.createElement("button");
    del.type = "button";
    del.className = "take-delete";
    del.dataset.id = t.id;
    del.setAttribute("aria-label", `Delete ${t.filename}`);
    del.textContent = "×";
    li.append(open, del);
    frag.appendChild(li);
  }
  if (takes.length === 0) {
    const p = document.createElement("p");
    p.className = "empty";
    p.textContent = "No takes yet. Record or upload some speech.";
    frag.appendChild(p);
  }
  container.replaceChildren(frag);
}
