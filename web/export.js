// Figures with their exports: the drawing as SVG or PNG, its data as CSV and JSON.
import {h} from './format.js';

function download(blob, name) {
  const a = h('a', {href: URL.createObjectURL(blob), download: name});
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}

export const svgText = (el) => `<?xml version="1.0" encoding="UTF-8"?>\n${new XMLSerializer().serializeToString(el)}`;

export function pngBlob(el, scale = 2) {
  return new Promise((resolve, reject) => {
    const w = Number(el.getAttribute('width')), hgt = Number(el.getAttribute('height'));
    const img = new Image();
    const url = URL.createObjectURL(new Blob([svgText(el)], {type: 'image/svg+xml'}));
    img.onload = () => {
      const canvas = h('canvas', {width: w * scale, height: hgt * scale});
      const ctx = canvas.getContext('2d');
      ctx.scale(scale, scale);
      ctx.drawImage(img, 0, 0, w, hgt);
      URL.revokeObjectURL(url);
      canvas.toBlob((b) => (b ? resolve(b) : reject(new Error('PNG encoding failed'))), 'image/png');
    };
    img.onerror = () => reject(new Error('the SVG did not load as an image'));
    img.src = url;
  });
}

export function csvText(columns, rows) {
  const cell = (v) => (v === null || v === undefined ? '' : /[",\n]/.test(String(v)) ? `"${String(v).replace(/"/g, '""')}"` : String(v));
  return [columns.join(','), ...rows.map((r) => r.map(cell).join(','))].join('\n') + '\n';
}

/// <figure> with the plot and buttons: data() -> {columns, rows, json}.
export function figure(name, caption, plotEl, data) {
  const bar = h('div', {class: 'exports', role: 'group', 'aria-label': `Export ${caption}`},
    h('button', {type: 'button', onclick: () => download(new Blob([svgText(plotEl)], {type: 'image/svg+xml'}), `${name}.svg`)}, 'SVG'),
    h('button', {type: 'button', onclick: async () => download(await pngBlob(plotEl), `${name}.png`)}, 'PNG'),
    h('button', {type: 'button', onclick: () => { const d = data(); download(new Blob([csvText(d.columns, d.rows)], {type: 'text/csv'}), `${name}.csv`); }}, 'CSV'),
    h('button', {type: 'button', onclick: () => download(new Blob([JSON.stringify(data().json, null, 1)], {type: 'application/json'}), `${name}.json`)}, 'JSON'));
  return h('figure', {'data-figure': name}, plotEl, h('figcaption', {}, caption, bar));
}
