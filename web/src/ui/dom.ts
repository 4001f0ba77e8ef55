// Small DOM builders for the panels (no framework: a few controls do).

export function byId<T extends HTMLElement = HTMLElement>(id: string): T {
  const e = document.getElementById(id);
  if (!e) throw new Error(`the page has no #${id}`);
  return e as T;
}

export function el<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  props: Partial<Record<string, string>> = {},
  ...children: (Node | string)[]
): HTMLElementTagNameMap[K] {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) if (v !== undefined) e.setAttribute(k, v);
  e.append(...children);
  return e;
}

export function button(label: string, onClick: () => void, props: Partial<Record<string, string>> = {}): HTMLButtonElement {
  const b = el('button', { type: 'button', ...props }, label);
  b.addEventListener('click', onClick);
  return b;
}

export interface Slider {
  row: HTMLElement;
  input: HTMLInputElement;
  set(v: number): void;
}

/** A labelled range input with its value shown; `format` renders the value. */
export function slider(
  label: string,
  opts: { min: number; max: number; step: number; value: number; id?: string; format?: (v: number) => string; title?: string },
  onInput: (v: number) => void,
  onChange?: (v: number) => void,
): Slider {
  const input = el('input', { type: 'range', min: String(opts.min), max: String(opts.max), step: String(opts.step), value: String(opts.value), id: opts.id, 'aria-label': label });
  const fmt = opts.format ?? ((v: number) => String(v));
  const value = el('span', { class: 'value' }, fmt(opts.value));
  const row = el('div', { class: 'row', title: opts.title }, el('label', opts.id ? { for: opts.id } : {}, label), input, value);
  input.addEventListener('input', () => {
    value.textContent = fmt(input.valueAsNumber);
    onInput(input.valueAsNumber);
  });
  if (onChange) input.addEventListener('change', () => onChange(input.valueAsNumber));
  return {
    row,
    input,
    set(v: number) {
      input.value = String(v);
      value.textContent = fmt(v);
    },
  };
}

export function checkbox(label: string, checked: boolean, onChange: (v: boolean) => void, props: Partial<Record<string, string>> = {}): HTMLLabelElement {
  const input = el('input', { type: 'checkbox', ...props });
  input.checked = checked;
  input.addEventListener('change', () => onChange(input.checked));
  return el('label', {}, input, label);
}

/** Segmented choice (e.g. Paint | Erase); returns the container and a setter. */
export function segmented<T extends string>(options: { value: T; label: string; id?: string }[], value: T, onChange: (v: T) => void): { el: HTMLElement; set(v: T): void } {
  const box = el('div', { class: 'segmented', role: 'group' });
  const buttons = options.map((o) =>
    button(o.label, () => {
      set(o.value);
      onChange(o.value);
    }, { id: o.id }),
  );
  const set = (v: T) => buttons.forEach((b, i) => b.setAttribute('aria-pressed', String(options[i].value === v)));
  box.append(...buttons);
  set(value);
  return { el: box, set };
}

/** Saves bytes or text as a download. */
export function download(name: string, data: BlobPart, type: string): void {
  const url = URL.createObjectURL(new Blob([data], { type }));
  const a = el('a', { href: url, download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}
