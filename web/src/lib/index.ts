// The library in a browser: fitGarment() runs each fit in a module Web Worker (browser_fit.ts);
// makeBody() and recommendSize() make the shopper's body and tell which size fits (body_browser.ts).
export * from './browser_fit';

export { makeBody, recommendSize, MeasurementError } from './body_browser';
export type { MadeBody, MeasurementInput, MakeBodyLibOptions, GarmentSize, RecommendSizeOptions, SizeTable, SizeRow, SizeGirthRow } from './body_browser';
