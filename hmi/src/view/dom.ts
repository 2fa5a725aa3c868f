// Minimal DOM construction helper.

type Child = Node | string | null | undefined | false;

export function h<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  attributes: Record<string, string | boolean | number | undefined> = {},
  ...children: Child[]
): HTMLElementTagNameMap[K] {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (value === undefined || value === false) continue;
    if (key === "class") node.className = String(value);
    else if (key === "testid") node.dataset.testid = String(value);
    else if (key === "text") node.textContent = String(value);
    else node.setAttribute(key, value === true ? "" : String(value));
  }
  for (const child of children) {
    if (child === null || child === undefined || child === false) continue;
    node.append(child);
  }
  return node;
}

/** Marks a control as needing the operator role: disabled in read-only mode with an explanation. */
export function operatorControl<T extends HTMLElement>(element: T): T {
  element.dataset.operate = "";
  return element;
}

export function setEnabled(element: HTMLButtonElement | HTMLInputElement | HTMLSelectElement | HTMLTextAreaElement, enabled: boolean, why = ""): void {
  element.disabled = !enabled;
  element.title = enabled ? "" : why;
}
