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

// Writes that change nothing: the same text, attribute or flag written again still replaces a text
// node or records an attribute mutation, and costs the page a style and layout pass. The views
// refresh at the snapshot rate; they write only what changed.

export function setText(element: Element, text: string): void {
  if (element.textContent !== text) element.textContent = text;
}

export function setData(element: HTMLElement | SVGElement, key: string, value: string): void {
  if (element.dataset[key] !== value) element.dataset[key] = value;
}

export function setAttr(element: Element, name: string, value: string): void {
  if (element.getAttribute(name) !== value) element.setAttribute(name, value);
}

export function setHidden(element: HTMLElement, hidden: boolean): void {
  if (element.hidden !== hidden) element.hidden = hidden;
}

export function setDisabled(element: HTMLButtonElement | HTMLInputElement | HTMLSelectElement | HTMLTextAreaElement, disabled: boolean): void {
  if (element.disabled !== disabled) element.disabled = disabled;
}

export function setTitle(element: HTMLElement, title: string): void {
  if (element.title !== title) element.title = title;
}

export function setEnabled(element: HTMLButtonElement | HTMLInputElement | HTMLSelectElement | HTMLTextAreaElement, enabled: boolean, why = ""): void {
  element.disabled = !enabled;
  element.title = enabled ? "" : why;
}
