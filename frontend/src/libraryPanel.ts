/** The Library view: the gesture units grouped by type, the info card, playing a unit. */
import { fetchLibrary, fetchLibraryMotion } from "./api";
import { el, errorText, markCurrent, type ShowMessage } from "./dom";
import { filterUnits, groupByType, type LibraryUnit } from "./library";
import { enableRowKeys, renderUnitCard, renderUnitList } from "./libraryView";
import { parseMotion } from "./motionJson";
import { playingUnit, unitPlaying } from "./playing";
import { canonicalSkeleton } from "./skeleton";
import type { Viewer } from "./viewer";

export class LibraryPanel {
  private units: LibraryUnit[] = [];
  private request: Promise<void> | null = null;
  /** Types the user opened while not filtering (groups start closed: 86 types, 784 units). */
  private readonly openTypes = new Set<string>();
  private readonly ui = {
    filter: el<HTMLInputElement>("library-filter"),
    count: el<HTMLSpanElement>("library-count"),
    list: el<HTMLElement>("library-list"),
    card: el<HTMLElement>("unit-card"),
    cardClose: el<HTMLButtonElement>("unit-card-close"),
  };

  constructor(
    private readonly viewer: Viewer,
    private readonly showMessage: ShowMessage,
    private readonly nextToken: () => () => boolean,
  ) {
    const ui = this.ui;
    ui.list.addEventListener("click", (ev) => {
      const button = (ev.target as HTMLElement).closest<HTMLButtonElement>("button.unit");
      const unit = button && this.units.find((u) => u.id === button.dataset.id);
      if (unit) void this.load(unit);
    });
    // Remember which groups the user opened; while filtering every group is open anyway.
    ui.list.addEventListener(
      "toggle",
      (ev) => {
        const d = ev.target;
        if (!(d instanceof HTMLDetailsElement) || !d.dataset.type || ui.filter.value.trim()) return;
        if (d.open) this.openTypes.add(d.dataset.type);
        else this.openTypes.delete(d.dataset.type);
      },
      true,
    );
    ui.filter.addEventListener("input", () => this.render());
    enableRowKeys(ui.filter, ui.list, "button.unit");
    ui.cardClose.addEventListener("click", () => this.hideCard());
    window.addEventListener("keydown", (ev) => {
      if (ev.key === "Escape" && !ui.card.hidden) this.hideCard();
    });
  }

  activeUnitId(): string | null {
    return playingUnit(this.viewer.playing);
  }

  /** Fetch the unit list once (on first use of the library view). */
  loadList(): Promise<void> {
    this.request ??= fetchLibrary()
      .then((list) => void (this.units = list))
      .catch((e: unknown) => this.showMessage(`Could not list the gesture library: ${errorText(e)}`))
      .then(() => {
        this.render();
        this.ui.list.dataset.loaded = "true";
      });
    return this.request;
  }

  render(): void {
    const query = this.ui.filter.value.trim();
    const shown = filterUnits(this.units, query);
    this.ui.count.textContent = shown.length === this.units.length ? `${this.units.length}` : `${shown.length} / ${this.units.length}`;
    const active = this.units.find((u) => u.id === this.activeUnitId());
    const open = new Set(this.openTypes);
    if (active) open.add(active.type);
    renderUnitList(this.ui.list, groupByType(shown), {
      openAll: query !== "",
      openTypes: open,
      emptyText: this.units.length === 0 ? "No gesture units on the server." : "No gesture matches.",
    });
    this.markActive();
  }

  markActive(): void {
    markCurrent(this.ui.list.querySelectorAll<HTMLButtonElement>("button.unit"), this.activeUnitId());
    const group = this.ui.list.querySelector(".unit.active")?.closest("details");
    if (group) group.open = true; // the playing unit is always in view
  }

  /** Scroll the list (only the list, not the page) to the playing unit. */
  scrollToActive(): void {
    const row = this.ui.list.querySelector<HTMLElement>(".unit.active");
    if (!row) return;
    const list = this.ui.list.getBoundingClientRect();
    const r = row.getBoundingClientRect();
    const header = 32; // the sticky group title
    if (r.top < list.top + header || r.bottom > list.bottom) this.ui.list.scrollTop += r.top - list.top - header - 8;
  }

  hideCard(): void {
    if (this.ui.card.hidden) return;
    this.ui.card.hidden = true;
    this.ui.card.closest(".stage")?.classList.remove("has-card");
    this.viewer.reframe(); // the card's room is free again
  }

  async load(unit: LibraryUnit): Promise<void> {
    const current = this.nextToken();
    this.viewer.status(`Loading ${unit.id}…`);
    try {
      const motion = parseMotion(await fetchLibraryMotion(unit.id), canonicalSkeleton);
      if (!current()) return;
      renderUnitCard(this.ui.card, unit);
      this.ui.card.closest(".stage")?.classList.add("has-card");
      this.viewer.load(motion, unitPlaying(unit.id), `library / ${unit.id}`, { framing: "gesture" });
      history.replaceState(null, "", `#library=${encodeURIComponent(unit.id)}`);
    } catch (e) {
      if (!current()) return;
      this.viewer.status(null);
      this.showMessage(`Could not load ${unit.id}: ${errorText(e)}`);
    }
  }

  /** `#library=<id>`: open the unit (clearing a filter that hides it). */
  async open(unitId: string): Promise<void> {
    await this.loadList();
    const unit = this.units.find((u) => u.id === unitId);
    if (!unit) return this.showMessage(`No gesture unit ${unitId}`);
    if (!filterUnits([unit], this.ui.filter.value).length) {
      this.ui.filter.value = "";
      this.render();
    }
    await this.load(unit);
    this.scrollToActive();
  }
}
