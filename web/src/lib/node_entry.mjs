// The package's Node entry (`import { fitGarment } from 'garment-fit'` under Node): the
// TypeScript library loaded through tsx's scoped tsImport, as the CLI runs from its sources;
// nothing is registered in the importing process.
import { tsImport } from 'tsx/esm/api';

const lib = await tsImport('./node.ts', import.meta.url);
export const { fitGarment, fitGarmentIn, FitGarmentError, makeBody, MeasurementError, recommendSize } = lib;
