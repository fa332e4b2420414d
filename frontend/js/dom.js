// A small element builder: h("a", {href: "/"}, "Home"). Text is always text, never HTML;
// `on…` attributes become event listeners (the page has no inline handlers).

export function h(tag, attrs, ...children) {
  const element = document.createElement(tag);
  for (const [name, value] of Object.entries(attrs || {})) {
    if (value === false || value === null || value === undefined) continue;
    if (name.startsWith("on")) element.addEventListener(name.slice(2), value);
    else if (name === "class") element.className = value;
    else element.setAttribute(name, value === true ? "" : String(value));
  }
  append(element, children);
  return element;
}

function append(element, children) {
  for (const child of children.flat(Infinity)) {
    if (child === null || child === undefined || child === false) continue;
    element.append(child instanceof Node ? child : String(child));
  }
}

export function main() {
  return document.getElementById("main");
}

// Replace the main area with `children` and give the page its title.
export function show(title, ...children) {
  document.title = `${title} · PacingLab`;
  const area = main();
  area.replaceChildren();
  append(area, children);
}

export function loading(what) {
  return h("p", { class: "loading", role: "status" }, `Loading ${what}…`);
}

export function link(href, text) {
  return h("a", { href }, text);
}

export function table(caption, headings, rows) {
  return h(
    "div",
    { class: "table-scroll" },
    h(
      "table",
      null,
      caption ? h("caption", null, caption) : null,
      h("thead", null, h("tr", null, headings.map((text) => h("th", { scope: "col" }, text)))),
      h("tbody", null, rows.map((cells) => h("tr", null, cells.map((cell) => h("td", null, cell))))),
    ),
  );
}

// A table of names and values, one row each: [["Length", "20 km"], ...].
export function keyValues(rows) {
  return h(
    "table",
    { class: "key-values" },
    h("tbody", null, rows.map(([name, value]) => h("tr", null, h("th", { scope: "row" }, name), h("td", null, value)))),
  );
}
