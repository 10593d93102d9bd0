// Forms that post to the API and show its problem documents next to the fields they name.
import { api, ApiError } from './api.js';

/** A number when the input reads as one, else the raw text: the API names what it cannot read. */
export function numberOf(input) {
  const v = input.value.trim();
  const n = Number(v);
  return v !== '' && Number.isFinite(n) ? n : v;
}

/**
 * Wires `form` to POST `body()` to `path`. Fields are `.field[data-pointer]` elements holding a
 * `[data-error-for]` slot; a problem lands at the field its JSON pointer (or query parameter)
 * names, or the nearest enclosing one, else in `formError`. On success `onCreated(response)`.
 */
export function postForm(form, { path, body, submit, status, formError, onCreated }) {
  function clearErrors() {
    formError.textContent = '';
    for (const e of form.querySelectorAll('[data-error-for]')) { e.hidden = true; e.textContent = ''; }
    for (const c of form.querySelectorAll('[aria-invalid]')) c.removeAttribute('aria-invalid');
  }

  function showProblem(err) {
    const ptr = err.pointer || (err.parameter ? `/${err.parameter}` : null);
    let f = null;
    if (ptr) {
      const fields = [...form.querySelectorAll('.field[data-pointer]')];
      for (let p = ptr; p && !f; p = p.slice(0, p.lastIndexOf('/'))) {
        f = fields.find((x) => x.dataset.pointer === p && !x.hidden) || null;
      }
    }
    const text = `${err.detail || err.title}${err.status ? ` (${err.status}${err.title ? ` ${err.title}` : ''})` : ''}`;
    if (!f) { formError.textContent = `${ptr ? `${ptr}: ` : ''}${text}`; return; }
    const e = f.querySelector('[data-error-for]');
    e.textContent = ptr !== f.dataset.pointer ? `${ptr}: ${text}` : text;
    e.hidden = false;
    const c = f.querySelector('input, select, textarea');
    if (c) { c.setAttribute('aria-invalid', 'true'); c.focus(); }
    f.scrollIntoView({ block: 'center' });
  }

  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    clearErrors();
    submit.disabled = true;
    status.textContent = 'queueing…';
    try {
      const res = await api(path, { method: 'POST', body: body() });
      status.textContent = '';
      onCreated(res);
    } catch (e) {
      status.textContent = '';
      if (e instanceof ApiError) showProblem(e); else formError.textContent = e.message;
    } finally {
      submit.disabled = false;
    }
  });
}
