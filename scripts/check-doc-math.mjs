// Renders every equation of the generated API documentation with KaTeX and fails on the
// first parse error: the check behind docs/katex-header.html.
//
//   node scripts/check-doc-math.mjs NODE_MODULES DOC_DIR
//
// NODE_MODULES holds `katex` and `jsdom` (scripts/check-doc-math.sh installs both,
// pinned), DOC_DIR is rustdoc's output for the crate (target/doc/rotor_ftc), built with
// `--html-in-header docs/katex-header.html`. Two passes per page:
// 1. The header's rule, read from the HTML: a `code` outside `pre` whose whole text is
//    `$…$` is inline math, a `pre class="language-math"` is display math. Each is rendered
//    with `throwOnError` and `strict: "error"`. Text outside code that still looks like
//    TeX between dollars (`$$`, or `$…\command…$`) fails too: rustdoc's Markdown mangles
//    such math.
// 2. The page itself in jsdom, its scripts run (the header's among them), the header's
//    KaTeX URL served from the installed browser build (`dist/katex.min.js`, the CDN's
//    file of that version): afterwards no math element may be left unrendered, the
//    rendered ones must be as many as pass 1 found, and none may be a `.katex-error`.
// Prints the counts; exits 1 on any failure, 2 on bad arguments.
import { createRequire } from "node:module";
import { readdirSync, readFileSync, statSync } from "node:fs";
import { join, relative } from "node:path";

const [modules, docDir] = process.argv.slice(2);
if (!modules || !docDir) {
    console.error("usage: node scripts/check-doc-math.mjs NODE_MODULES DOC_DIR");
    process.exit(2);
}
const load = createRequire(join(modules, "katex", "package.json"));
const katex = load("katex");
const { JSDOM } = load("jsdom");
const { ResourceLoader } = load("jsdom");
const katexBrowser = readFileSync(join(modules, "katex", "dist", "katex.min.js"));

// The page's resources as a browser offline but for the CDN would get them: the header's
// `katex.min.js` is KaTeX's browser build from disk (the CDN's file for this version),
// every other script and style sheet (rustdoc's own, KaTeX's CSS) is empty.
class CdnFromDisk extends ResourceLoader {
    fetch(url) {
        const isKatex = new RegExp(`/npm/katex@${katex.version.replace(/\./g, "\\.")}/dist/katex\\.min\\.js$`).test(url);
        return Promise.resolve(isKatex ? katexBrowser : Buffer.from(""));
    }
}

function htmlFiles(dir) {
    return readdirSync(dir).flatMap((name) => {
        const path = join(dir, name);
        if (statSync(path).isDirectory()) return htmlFiles(path);
        return name.endsWith(".html") ? [path] : [];
    });
}

const entities = { "&lt;": "<", "&gt;": ">", "&amp;": "&", "&quot;": '"', "&#39;": "'", "&apos;": "'", "&nbsp;": " " };
function decode(html) {
    return html
        .replace(/<[^>]*>/g, "")
        .replace(/&#(\d+);/g, (_, d) => String.fromCodePoint(Number(d)))
        .replace(/&#x([0-9a-fA-F]+);/g, (_, h) => String.fromCodePoint(parseInt(h, 16)))
        .replace(/&[a-z]+;|&#39;/g, (e) => entities[e] ?? e);
}

let inline = 0;
let display = 0;
const failures = [];
const files = htmlFiles(docDir);
let pagesRun = 0;
for (const file of files) {
    let html = readFileSync(file, "utf8");
    const original = html;
    const [inlineBefore, displayBefore] = [inline, display];
    const where = relative(docDir, file);
    const render = (tex, displayMode) => {
        try {
            katex.renderToString(tex, { displayMode, throwOnError: true, strict: "error" });
        } catch (e) {
            failures.push(`${where}: ${e.message}\n    in: ${tex.trim().slice(0, 200)}`);
        }
    };
    html = html.replace(/<pre class="language-math"[^>]*>([\s\S]*?)<\/pre>/g, (_, body) => {
        display += 1;
        render(decode(body), true);
        return " ";
    });
    html = html.replace(/<pre[\s\S]*?<\/pre>/g, " ");
    html = html.replace(/<code>([\s\S]*?)<\/code>/g, (whole, body) => {
        const text = decode(body);
        if (/^\$[^$]+\$$/.test(text)) {
            inline += 1;
            render(text.slice(1, -1), false);
        }
        return " ";
    });
    // What is left is prose: no TeX may be left in it.
    const main = html.match(/<section id="main-content"[\s\S]*<\/section>/);
    const prose = decode(main ? main[0] : "");
    const raw = prose.match(/\$\$[\s\S]{0,80}|\$[^$\n]{0,200}\\[A-Za-z]+[^$\n]{0,200}\$/);
    if (raw) failures.push(`${where}: TeX outside a code span or math block: ${raw[0].slice(0, 120)}`);
    const [pageInline, pageDisplay] = [inline - inlineBefore, display - displayBefore];
    if (pageInline + pageDisplay > 0) {
        pagesRun += 1;
        await runHeader(where, original, pageInline, pageDisplay);
    }
}

// Pass 2: the page in jsdom, its inline scripts (the header's) run with KaTeX loaded.
async function runHeader(where, html, expectInline, expectDisplay) {
    let loaded;
    const done = new Promise((resolve) => (loaded = resolve));
    const dom = new JSDOM(html, {
        runScripts: "dangerously",
        resources: new CdnFromDisk(),
        beforeParse(window) {
            window.addEventListener("load", () => window.setTimeout(loaded, 0));
        },
    });
    await done;
    const doc = dom.window.document;
    const left = doc.querySelectorAll("pre.language-math").length;
    const leftInline = [...doc.querySelectorAll("code")].filter(
        (c) => !c.closest("pre") && /^\$[^$]+\$$/.test(c.textContent),
    ).length;
    const shown = [doc.querySelectorAll(".math-inline .katex").length, doc.querySelectorAll(".math-display .katex-display").length];
    const errors = doc.querySelectorAll(".katex-error").length;
    if (left + leftInline > 0 || shown[0] !== expectInline || shown[1] !== expectDisplay || errors > 0) {
        failures.push(
            `${where}: the header left ${leftInline} inline and ${left} display equations unrendered, ` +
                `rendered ${shown[0]}/${expectInline} inline and ${shown[1]}/${expectDisplay} display, ${errors} KaTeX errors`,
        );
    }
    dom.window.close();
}
console.log(
    `check-doc-math: ${files.length} pages, ${inline} inline and ${display} display equations rendered by KaTeX ` +
        `${katex.version}; the header run on the ${pagesRun} pages that have them`,
);
if (inline + display === 0) failures.push("no equation found: is DOC_DIR rustdoc's output for the crate?");
if (failures.length > 0) {
    console.error(failures.join("\n"));
    console.error(`check-doc-math: ${failures.length} failure(s)`);
    process.exit(1);
}
