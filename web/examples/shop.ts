// The example shop page: the try-on element plus a row of choices that sets its body.
import '../src/component/garment_fit_view';

const view = document.querySelector('garment-fit-view')!;
const note = document.getElementById('fit-note')!;

// A row of toggle buttons: pressing one sets `attribute` on the view to its data value.
function choiceRow(rowId: string, key: 'body', attribute: string): void {
  const buttons = [...document.querySelectorAll<HTMLButtonElement>(`#${rowId} button`)];
  for (const b of buttons) {
    b.addEventListener('click', () => {
      for (const other of buttons) other.setAttribute('aria-pressed', String(other === b));
      view.setAttribute(attribute, b.dataset[key]!);
    });
  }
}
choiceRow('bodies', 'body', 'body');

view.addEventListener('progress', () => {
  note.textContent = view.status === 'fitting' ? 'Fitting the dress to this figure…' : 'Loading…';
});
view.addEventListener('done', (e) => {
  const ms = e.detail.timings_ms.total;
  note.textContent = `Fitted on your device in ${(ms / 1000).toFixed(1)} s — nothing was uploaded.`;
});
view.addEventListener('error', (e) => {
  note.textContent = `The try-on is not available: ${e.detail}`;
});
