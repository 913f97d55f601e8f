/** The Takes view: the history of takes kept by the server (newest first), open one, delete one. */
import { ApiError } from "./api";
import { el, errorText, type ShowMessage } from "./dom";
import { mergeTake, renderTakeList } from "./history";
import { deleteTake, fetchTakes, type Take } from "./takesApi";

export class TakesView {
  private takes: Take[] = [];
  private readonly ui = {
    list: el<HTMLUListElement>("take-list"),
    count: el<HTMLSpanElement>("take-count"),
  };
  /** A row was clicked: play that take. */
  onOpen: ((id: string) => void) | null = null;
  /** A take was deleted on the server. */
  onDeleted: ((id: string) => void) | null = null;

  constructor(
    private readonly showMessage: ShowMessage,
    /** The id of the take on the stage (marked in the list), or null. */
    private readonly currentId: () => string | null,
  ) {
    this.ui.list.addEventListener("click", (ev) => {
      const target = ev.target as HTMLElement;
      const del = target.closest<HTMLButtonElement>("button.take-delete");
      if (del?.dataset.id) return void this.remove(del.dataset.id);
      const open = target.closest<HTMLButtonElement>("button.take");
      if (open?.dataset.id) this.onOpen?.(open.dataset.id);
    });
  }

  async refresh(): Promise<void> {
    try {
      this.takes = await fetchTakes();
    } catch (e) {
      if (!(e instanceof ApiError && e.status === 404)) this.showMessage(`Could not list the takes: ${errorText(e)}`);
    }
    this.render();
    this.ui.list.dataset.loaded = "true";
  }

  /** A take was made or changed (queued, running, done, failed): show it in the list. */
  merge(take: Take): void {
    this.takes = mergeTake(this.takes, take);
    this.render();
  }

  render(): void {
    renderTakeList(this.ui.list, this.takes, this.currentId());
    this.ui.count.textContent = this.takes.length ? String(this.takes.length) : "";
  }

  private async remove(id: string): Promise<void> {
    try {
      await deleteTake(id);
      this.takes = this.takes.filter((t) => t.id !== id);
      this.onDeleted?.(id);
      this.render();
    } catch (e) {
      this.showMessage(`Could not delete the take: ${errorText(e)}`);
    }
  }
}
