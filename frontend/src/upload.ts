/** What a dropped or chosen file is for: speech to synthesise from, a motion to play, or an avatar. */

export type FileKind = "audio" | "bvh" | "motion-json" | "avatar" | "unknown";

const AUDIO_EXT = /\.(wav|wave|mp3|ogg|oga|opus|webm|weba|m4a|mp4|aac|flac|aif|aiff|caf|mka)$/i;

export function classifyFile(name: string, type: string): FileKind {
  const n = name.toLowerCase();
  if (n.endsWith(".bvh")) return "bvh";
  if (n.endsWith(".json")) return "motion-json";
  if (n.endsWith(".glb")) return "avatar";
  if (AUDIO_EXT.test(n) || type.startsWith("audio/") || type === "video/webm") return "audio";
  return "unknown";
}

/** The `accept` list of the audio file input. */
export const AUDIO_ACCEPT = "audio/*,.wav,.mp3,.ogg,.opus,.webm,.m4a,.flac";

/** A user-facing reason not to upload `file`, or null when it looks fine (size and duration limits are the server's). */
export function uploadProblem(file: { readonly name: string; readonly size: number; readonly type: string }): string | null {
  if (file.size === 0) return `${file.name} is empty`;
  if (classifyFile(file.name, file.type) !== "audio") return `${file.name} is not an audio file`;
  return null;
}

/** Drag-and-drop on the whole window: shows a hint while files are over it, hands the first file on. */
export function enableWindowDrop(hint: HTMLElement, onFile: (file: File) => void): void {
  let depth = 0;
  window.addEventListener("dragenter", (ev) => {
    if (!ev.dataTransfer?.types.includes("Files")) return;
    depth++;
    hint.hidden = false;
  });
  window.addEventListener("dragleave", () => {
    depth = Math.max(0, depth - 1);
    if (depth === 0) hint.hidden = true;
  });
  window.addEventListener("dragover", (ev) => ev.preventDefault());
  window.addEventListener("drop", (ev) => {
    ev.preventDefault();
    depth = 0;
    hint.hidden = true;
    const file = ev.dataTransfer?.files[0];
    if (file) onFile(file);
  });
}
